# The emulated rig: the simulation model in a separate process, in real time, behind the same
# driver protocol as the NI card (pneumatic_env/hardware/emulator.py).  Same calibration and
# safety limits as configs/hardware/paper_rig_ni.yaml, so the whole hardware stack (timing,
# volts, safety, shutdown) runs on any machine.
default:
  driver: emulated
  control_period: 1.0e-3      # s: a Python loop on a shared PC, not the paper's 100 us xPC loop
  timer_spin: 1.0e-4          # s of busy-wait at the end of each period
  settle_time: 0.0            # s
  plant: {}                   # nominal model = PlantParams defaults (paper Table 2 + docs/model.md sec. 10)
  reference:
    kinds: [sine]
    amplitude: 90.0
    frequency: 1.0
  env:
    frame_skip: 1
  calibration:
    # FESTO SDE-10, 0..10 bar gauge -> 0..10 V: absolute Pa = 1e+5 * V + P_atm
    # (P_atm = the model's exhaust pressure, 101 kPa, so the emulated sensors read the model)
    p_left: {gain: 1.0e+5, offset: 101.0e+3, v_min: 0.0, v_max: 10.0, tolerance: 0.25}
    p_right: {gain: 1.0e+5, offset: 101.0e+3, v_min: 0.0, v_max: 10.0, tolerance: 0.25}
    # FESTO MLD-POT-500, 0..0.5 m -> 0..10 V
    x: {gain: 0.05, offset: 0.0, v_min: 0.0, v_max: 10.0, tolerance: 0.25}
    # FESTO MPYE-5, 0..10 V, 5 V = spool centred: u = (V - 5) / 5 * u_max
    valve: {v_min: 0.0, v_max: 10.0, v_neutral: 5.0, invert: false}
  safety:
    pressure_min: 50.0e+3      # Pa absolute
    pressure_max: 650.0e+3     # Pa absolute (supply 608 kPa)
    force_max: 200.0          # N
    velocity_max: 1.0         # m/s
    stroke_margin: 0.02       # m from each end stop
    watchdog_timeout: 0.05    # s without a fresh (non-neutral) command -> neutral
    watchdog_action: fault    # fault (latch) | neutral (count only)
    overrun_tolerance: 0.5    # a tick later than 0.5 periods is an overrun
    max_overruns: 200         # per episode, then terminated
  emulator:
    mode: realtime            # realtime | lockstep
    seed: 0
    reset_plant: true         # reset() puts the emulated piston back at its initial state
    integration_period: 1.0e-4  # s, the plant's RK4 grid inside the emulator (4 substeps)
    substeps: 4
    reply_timeout: 2.0        # s: the emulated DAQ timeout (catches a hung child; a loaded host stalls 100s of ms)
    startup_timeout: 120.0    # s (the first start compiles the jitted plant)
    plant: {}                 # overrides of the emulated "true" plant, e.g. {beta: 0.6}
