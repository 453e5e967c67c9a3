# An emulated rig for the identification walk-through (docs/identification.md): the nominal model
# is the paper's rig (PlantParams defaults), the emulated "true" plant differs from it in the
# values a user would not know before identifying the rig (emulator.plant, below). The
# identifier is never told these values; docs/identification.md does not quote them.
# The plant runs in lock-step with the loop (emulator.mode) and overruns are counted, not fatal
# (safety.max_overruns): a walk-through that gives the same numbers on a loaded PC.
default:
  driver: emulated
  control_period: 1.0e-3
  timer_spin: 1.0e-4
  settle_time: 0.0
  plant: {}
  reference:
    kinds: [sine]
    amplitude: 90.0
    frequency: 1.0
  env:
    frame_skip: 1
  calibration:
    p_left: {gain: 1.0e+5, offset: 101.0e+3, v_min: 0.0, v_max: 10.0, tolerance: 0.25}
    p_right: {gain: 1.0e+5, offset: 101.0e+3, v_min: 0.0, v_max: 10.0, tolerance: 0.25}
    x: {gain: 0.05, offset: 0.0, v_min: 0.0, v_max: 10.0, tolerance: 0.25}
    valve: {v_min: 0.0, v_max: 10.0, v_neutral: 5.0, invert: false}
  safety:
    pressure_min: 50.0e+3
    pressure_max: 650.0e+3
    force_max: 200.0
    velocity_max: 1.0
    stroke_margin: 0.02
    watchdog_timeout: 0.05
    watchdog_action: fault
    overrun_tolerance: 0.5
    max_overruns: 1000000
  emulator:
    mode: lockstep
    seed: 7
    reset_plant: true
    integration_period: 1.0e-4
    substeps: 4
    reply_timeout: 2.0
    startup_timeout: 120.0
    plant:
      beta: 0.55
      alpha: 1.25
      dead_volume_left: 2.4e-5
      dead_volume_right: 1.8e-5
      valve_frequency: 85.0
      valve_damping: 0.75
      static_friction: 48.0
      coulomb_friction: 30.0
      viscous_friction: 170.0
      stribeck_velocity: 0.015
      pressure_noise: 1500.0
      position_noise: 3.0e-5
