# Wide domain randomization: Table 2's uncertainty ranges and generous spreads of the
# values the paper does not give (ASSUMPTIONS of docs/model.md sec. 10). Drawn uniformly at every reset.
default:
  plant: {}
  randomize:
    alpha: [1.0, 1.3997]            # -      Table 2
    beta: [0.3, 1.1]                # -      inside Table 2's [0.075, 1.3297]
    alpha_variation: [0.0, 0.05]    # -      bounded time variation of alpha(t)
    beta_variation: [0.0, 0.1]      # -      bounded time variation of beta(t)
    alpha_phase: [-3.14159, 3.14159]
    beta_phase: [-3.14159, 3.14159]
    variation_frequency: [0.05, 0.5]  # Hz
    static_friction: [45.0, 75.0]   # N
    coulomb_friction: [30.0, 45.0]  # N
    viscous_friction: [100.0, 200.0]  # N s/m
    lugre_stiffness: [5.0e+4, 2.0e+5]   # N/m
    mass: [0.3, 1.0]                # kg
    dead_volume_left: [1.0e-5, 3.0e-5]   # m^3
    dead_volume_right: [1.0e-5, 3.0e-5]  # m^3
    initial_position: [0.15, 0.35]  # m
    load_mode: [free, free, force, spring, contact]
    load_force_amplitude: [0.0, 20.0]  # N
    load_force_frequency: [0.2, 2.0]   # Hz
    spring_stiffness: [200.0, 2000.0]  # N/m
    spring_position: [0.2, 0.3]     # m
    pressure_noise: [500.0, 2000.0] # Pa
    position_noise: [1.0e-5, 5.0e-5]  # m
  reference:
    kinds: [sine, triangle, tooth, random, chirp]
    amplitude: [60.0, 100.0]
    frequency: [0.5, 3.0]
    random_phase: false
  env:
    frame_skip: 1
