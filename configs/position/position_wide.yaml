# PneumaticPosition-v0 over randomized plants: the wide.yaml ranges (Table 2's alpha/beta
# intervals, friction, mass 0.3-1 kg, dead volumes, noise), the start position drawn over the
# middle of the stroke, and loads a position loop can carry (free piston, an external force up
# to 20 N, a soft spring; no contact wall, which would block the motion).
default:
  preset: wide
  randomize:
    initial_position: [0.15, 0.35]      # m
    load_mode: [free, free, force, spring]
    spring_stiffness: [100.0, 500.0]    # N/m
  reference:
    kinds: [sine, step, moves, random]
    amplitude: [0.02, 0.12]
    frequency: [0.2, 1.0]
    v_max: [0.2, 0.5]
    a_max: [2.0, 5.0]
  env:
    frame_skip: 10
