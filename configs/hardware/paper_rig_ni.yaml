# The paper's rig on an NI-DAQmx card (docs/hardware.md: wiring table, calibration, first run).
# FESTO DGP-25-500 cylinder, MPYE-5-1/8-LF-010B servovalve, 2 x SDE-10 pressure sensors,
# MLD-POT-500-TLF position sensor, NI PCI-6052E (any card with 3 AI + 1 AO, 0..10 V, works).
# EVERY calibration value below is a data-sheet default: measure yours (docs/hardware.md, sec. 3).
# Software limits are no substitute for a hardware emergency stop and a pressure relief valve.
default:
  driver: ni
  control_period: 1.0e-3      # s: software-timed loop on a general-purpose OS
  timer_spin: 2.0e-4          # s of busy-wait at the end of each period
  settle_time: 0.5            # s with the valve at neutral at every reset
  plant: {}                   # nominal model = PlantParams defaults (paper Table 2 + docs/model.md sec. 10)
  reference:
    kinds: [sine]
    amplitude: 20.0           # N: start small (docs/hardware.md, "first safe run")
    frequency: 0.5
  env:
    frame_skip: 1
  ni:
    p_left: Dev1/ai0          # SDE-10 on the left chamber (port 2 of the valve)
    p_right: Dev1/ai1         # SDE-10 on the right chamber (port 4)
    x: Dev1/ai2               # MLD-POT-500 wiper
    valve: Dev1/ao0           # MPYE-5 set-point input (0..10 V)
    terminal: RSE             # nidaqmx.constants.TerminalConfiguration member name
    ai_min: -10.0             # V: wider than the sensors' 0..10 V, so a fault reads implausible
    ai_max: 10.0
    read_timeout: 0.01        # s
    watchdog: auto            # the card's watchdog timer sets the valve to v_neutral if the program dies (auto | on | off)
    watchdog_device: ""       # device owning the timer; "" = the valve channel's (Dev1); a cDAQ chassis, e.g. cDAQ1
  calibration:
    # SDE-10, 0..10 bar gauge -> 0..10 V: absolute Pa = 1e+5 * V + P_atm (measure P_atm!)
    p_left: {gain: 1.0e+5, offset: 101325.0, v_min: 0.0, v_max: 10.0, tolerance: 0.25}
    p_right: {gain: 1.0e+5, offset: 101325.0, v_min: 0.0, v_max: 10.0, tolerance: 0.25}
    # MLD-POT-500, 0..0.5 m -> 0..10 V (measure both end stops)
    x: {gain: 0.05, offset: 0.0, v_min: 0.0, v_max: 10.0, tolerance: 0.25}
    # MPYE-5, 5 V = spool centred (measure your valve's null, it is rarely exactly 5.000 V)
    valve: {v_min: 0.0, v_max: 10.0, v_neutral: 5.0, invert: false}
  safety:
    pressure_min: 50.0e+3      # Pa absolute: below it a sensor is unplugged or broken
    pressure_max: 650.0e+3     # Pa absolute: keep the relief valve below the cylinder's rating
    force_max: 150.0          # N: what the load and the fixture can take
    velocity_max: 0.5         # m/s
    stroke_margin: 0.03       # m from each end stop
    watchdog_timeout: 0.05    # s
    watchdog_action: fault
    overrun_tolerance: 0.5
    max_overruns: 100
