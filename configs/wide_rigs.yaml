# Draws that cover what unseen rigs vary: wide_geometry (configs/wide_geometry.yaml) widened to
# other bores (20-40 mm: piston areas 3.1e-4 to 1.26e-3 m^2, drawn apart for a rod side or
# not), strokes of 0.3-0.6 m, supplies of 3-6.5 bar gauge, the valve's port width (4-11 mm) and
# bandwidth 40-150 Hz (a slow servo valve to a fast proportional one), dead volumes from a
# third to three times the default tubing, and (in the reference block) square waves up to
# 16.7 Hz, i.e. jumps down to 30 ms apart. Every draw is another rig whose engineer knows its
# datasheet: the base controller's nominal model takes the drawn areas, stroke, supply and port
# width (env.nominal_follows); alpha_n, beta_n (Table 2's) and the dead volumes (1.5e-5 m^3, the
# tubing estimate) stay the model's, so beta, alpha, the dead volumes and the valve's bandwidth
# are what the model does not know, as on a real rig. Positions (start, springs, contacts,
# imposed motion) stay within the shortest stroke, 0.3 m. A training preset for residual
# policies meant for rigs never seen (docs/residual.md); the held-out evaluation stays on
# wide_full, paper_rig and second_rig. Maximum force S (P_s - P_e): 93 N at the smallest
# corner (3.1e-4 m^2 at 400 kPa absolute), 820 N at the largest.
default:
  plant:
    initial_position: 0.15            # m    mid-stroke of the shortest rig
  randomize:
    area_left: [3.1e-4, 1.26e-3]      # m^2  20-40 mm bore
    area_right: [3.1e-4, 1.26e-3]     # m^2
    stroke: [0.3, 0.6]                # m
    supply_pressure: [4.0e+5, 7.5e+5] # Pa absolute (3-6.5 bar gauge)
    port_width: [0.004, 0.011]        # m
    valve_frequency: [40.0, 150.0]    # Hz
    alpha: [1.0, 1.3997]              # -      Table 2
    beta: [0.075, 1.3297]             # -      Table 2
    alpha_variation: [0.0, 0.05]
    beta_variation: [0.0, 0.1]
    alpha_phase: [-3.14159, 3.14159]
    beta_phase: [-3.14159, 3.14159]
    variation_frequency: [0.05, 0.5]  # Hz
    static_friction: [60.0, 110.0]    # N      (>= coulomb_friction: the Stribeck curve falls)
    coulomb_friction: [25.0, 60.0]    # N
    viscous_friction: [80.0, 260.0]   # N s/m
    lugre_stiffness: [5.0e+4, 2.0e+5] # N/m
    mass: [0.3, 1.5]                  # kg
    dead_volume_left: [5.0e-6, 4.5e-5]   # m^3
    dead_volume_right: [5.0e-6, 4.5e-5]  # m^3
    initial_position: [0.005, 0.295]  # m
    load_mode: [free, free, force, spring, contact, motion]
    load_force_offset: [-40.0, 40.0]  # N
    load_force_amplitude: [0.0, 30.0] # N
    load_force_frequency: [0.1, 2.0]  # Hz
    spring_stiffness: [200.0, 3000.0] # N/m
    spring_position: [0.08, 0.22]     # m
    motion_center: [0.1, 0.2]         # m
    motion_amplitude: [0.0, 0.08]     # m
    motion_frequency: [0.1, 1.0]      # Hz
    pressure_noise: [500.0, 3000.0]   # Pa
    position_noise: [1.0e-5, 5.0e-5]  # m
  reference:
    kinds: [sine, sine, triangle, tooth, square, random, chirp, step]
    amplitude: [10.0, 150.0]          # N
    frequency: [0.2, 5.0]             # Hz
    square_frequency: [0.5, 16.7]     # Hz: jumps 1 / (2 f) apart, down to 30 ms
    offset: [-60.0, 60.0]             # N
    random_phase: true
  env:
    frame_skip: 1
    nominal_follows: [area_left, area_right, stroke, supply_pressure, port_width]
