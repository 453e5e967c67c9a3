# wide_full's randomization (configs/wide_full.yaml) on rigs of other sizes: the piston areas
# (bores of 24-34 mm, rod or no rod), the supply pressure (4-6.5 bar gauge), the valve's port
# width (4-11 mm: the LF and HF valves of one family and between) and bandwidth (80-120 Hz),
# wider friction and dead volumes. Every draw is another rig whose engineer knows its datasheet
# geometry: the base controller's nominal model takes the drawn areas, supply and port width
# (env.nominal_follows), while alpha_n, beta_n (Table 2's) and the dead volumes (1.5e-5 m^3,
# the tubing estimate) stay the model's, so beta, alpha and the dead volumes are what differs
# from the model, as on a real rig. A training preset for residual policies that must carry
# over to other rigs (configs/train/residual_gain.yaml); the held-out evaluation stays on
# wide_full, paper_rig and second_rig (docs/residual.md). Maximum force S (P_s - P_e) is
# 180 N at the smallest corner (4.5e-4 m^2 at 500 kPa) and 580 N at the largest.
default:
  plant: {}
  randomize:
    area_left: [4.5e-4, 9.0e-4]       # m^2   24-34 mm bore
    area_right: [4.5e-4, 9.0e-4]      # m^2   drawn apart: a rod side or not
    supply_pressure: [5.0e+5, 7.5e+5] # Pa absolute
    port_width: [0.004, 0.011]        # m
    valve_frequency: [80.0, 120.0]    # Hz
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
    dead_volume_left: [1.0e-5, 4.0e-5]   # m^3
    dead_volume_right: [1.0e-5, 4.0e-5]  # m^3
    initial_position: [0.005, 0.495]  # m
    load_mode: [free, free, force, spring, contact, motion]
    load_force_offset: [-40.0, 40.0]  # N
    load_force_amplitude: [0.0, 30.0] # N
    load_force_frequency: [0.1, 2.0]  # Hz
    spring_stiffness: [200.0, 3000.0] # N/m
    spring_position: [0.15, 0.35]     # m
    motion_center: [0.15, 0.35]       # m
    motion_amplitude: [0.0, 0.08]     # m
    motion_frequency: [0.1, 1.0]      # Hz
    pressure_noise: [500.0, 3000.0]   # Pa
    position_noise: [1.0e-5, 5.0e-5]  # m
  reference:
    kinds: [sine, sine, triangle, tooth, random, chirp, step]
    amplitude: [10.0, 150.0]          # N
    frequency: [0.2, 5.0]             # Hz
    offset: [-60.0, 60.0]             # N
    random_phase: true
  env:
    frame_skip: 1
    nominal_follows: [area_left, area_right, supply_pressure, port_width]
