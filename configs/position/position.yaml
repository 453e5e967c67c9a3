# PneumaticPosition-v0 on the paper's rig: the plant of paper_rig.yaml (no randomization), and
# position references drawn at every reset: sines, steps, point-to-point moves and smooth random
# signals about the start position (docs/position.md). Lengths in m, speeds in m/s.
default:
  preset: paper_rig
  reference:
    kinds: [sine, step, moves, random]
    amplitude: [0.02, 0.15]    # m: sine amplitude, step size, move length, random amplitude
    frequency: [0.2, 1.0]      # Hz: sine frequency; upper band edge of the random signal
    centre: [0.25, 0.25]       # m: not used (the reference starts at initial_position)
    v_max: [0.2, 0.5]          # m/s, moves
    a_max: [2.0, 5.0]          # m/s^2, moves
    dwell: [0.3, 0.6]          # s between moves
    n_moves: 4
    step_time: 0.1             # s
  env:
    frame_skip: 10             # agent at 1 ms
