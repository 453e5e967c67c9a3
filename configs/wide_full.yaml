# Full-coverage randomization for training and held-out evaluation of residual policies:
# Table 2's whole uncertainty intervals (beta in [0.075, 1.3297], alpha in [1, 1.3997]),
# sensor noise up to 3 kPa, references 0.2-5 Hz and 10-150 N with force offsets, constant and
# slow external loads, springs, contacts and imposed motion, and the piston starting anywhere
# on the stroke (next to a stop included). Drawn uniformly at every reset. Design 1's nominal
# model stays the plant block's (Table 2 + docs/model.md assumptions).
default:
  plant: {}
  randomize:
    alpha: [1.0, 1.3997]            # -      Table 2
    beta: [0.075, 1.3297]           # -      Table 2 (the paper rig's calibrated 1.15 inside)
    alpha_variation: [0.0, 0.05]    # -      bounded time variation of alpha(t)
    beta_variation: [0.0, 0.1]      # -      bounded time variation of beta(t)
    alpha_phase: [-3.14159, 3.14159]
    beta_phase: [-3.14159, 3.14159]
    variation_frequency: [0.05, 0.5]  # Hz
    static_friction: [45.0, 75.0]   # N
    coulomb_friction: [25.0, 45.0]  # N
    viscous_friction: [80.0, 200.0] # N s/m
    lugre_stiffness: [5.0e+4, 2.0e+5]   # N/m
    mass: [0.3, 1.5]                # kg
    dead_volume_left: [1.0e-5, 3.0e-5]   # m^3
    dead_volume_right: [1.0e-5, 3.0e-5]  # m^3
    initial_position: [0.005, 0.495]  # m (whole stroke, next to both stops)
    load_mode: [free, free, force, spring, contact, motion]
    load_force_offset: [-40.0, 40.0]   # N   constant external load (mode 'force')
    load_force_amplitude: [0.0, 30.0]  # N
    load_force_frequency: [0.1, 2.0]   # Hz  slow external loads
    spring_stiffness: [200.0, 3000.0]  # N/m
    spring_position: [0.15, 0.35]   # m
    motion_center: [0.15, 0.35]     # m   imposed motion (mode 'motion')
    motion_amplitude: [0.0, 0.08]   # m
    motion_frequency: [0.1, 1.0]    # Hz
    pressure_noise: [500.0, 3000.0] # Pa
    position_noise: [1.0e-5, 5.0e-5]  # m
  reference:
    kinds: [sine, sine, triangle, tooth, random, chirp, step]
    amplitude: [10.0, 150.0]        # N
    frequency: [0.2, 5.0]           # Hz
    offset: [-60.0, 60.0]           # N   (offsets push a free piston into a stop)
    random_phase: true
  env:
    frame_skip: 1
