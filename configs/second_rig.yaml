# A second rig, clearly different from the paper's (configs/paper_rig.yaml), to check that
# results carry over: a 32 mm bore rodless cylinder (FESTO DGC-32-400-class: piston area
# pi (16 mm)^2 = 8.04e-4 m^2, 1.64 x the paper's DGP-25), 0.4 m stroke, a 1.2 kg carriage with
# its tool (3.7 x the paper's 0.326 kg), 5 bar gauge supply (501 kPa absolute instead of
# 608 kPa) and the high-flow valve of the same family (MPYE-5-1/8-HF: about twice the LF's
# nominal flow, so port width W = 10 mm instead of 5 mm), with longer tubing (larger dead
# volumes). Maximum force S (P_s - P_e) = 322 N, so the benchmark's 150 N references stay
# inside it.
#
# Two blocks, as on a real rig:
#   default: the TRUE plant (what the simulation integrates).
#   nominal: Design 1's model of it (what the engineer believes: datasheet geometry, the
#            design supply, a flow test's beta and the tubing volume as estimated); fields not
#            listed are the default block's plant, with alpha_n = 1.1999 (Table 2).
# The true plant differs from the nominal in beta (0.62 vs 0.85: beta~ = 0.73, inside
# Table 2's uncertainty ratio [0.107, 1.893]), alpha (1.3 vs 1.1999), the dead volumes
# (+28 %, +36 %: unmeasured tubing) and friction (larger seals), which the controllers do not
# model. Every value is a physically plausible choice, not a measurement: the rig does not
# exist; it is a test case (docs/benchmark.md, "second_rig").
default:
  plant:
    stroke: 0.4                   # m
    area_left: 8.04e-4            # m^2  (32 mm bore)
    area_right: 8.04e-4           # m^2
    dead_volume_left: 3.2e-5      # m^3  (true: longer tubing than estimated)
    dead_volume_right: 3.4e-5     # m^3
    supply_pressure: 501.0e+3     # Pa absolute (5 bar gauge)
    exhaust_pressure: 101.0e+3    # Pa absolute
    alpha: 1.3                    # -    true polytropic coefficient (faster, more adiabatic)
    beta: 0.62                    # -    true lumped flow coefficient
    port_width: 0.010             # m    high-flow valve
    spool_max: 0.002              # m
    valve_frequency: 90.0         # Hz   slightly slower spool of the larger valve
    mass: 1.2                     # kg   carriage + tool
    static_friction: 85.0         # N    32 mm seals
    coulomb_friction: 60.0        # N
    viscous_friction: 220.0       # N s/m
    initial_position: 0.2         # m    mid-stroke
    initial_pressure_left: 301.0e+3   # Pa, half-way between exhaust and supply
    initial_pressure_right: 301.0e+3  # Pa
    pressure_noise: 2000.0        # Pa   1 sigma
    spring_position: 0.2          # m    mid-stroke (for spring/contact load cases)
    motion_center: 0.2            # m
  randomize: {}
  reference:
    kinds: [sine]
    amplitude: 90.0
    frequency: 1.0
  env:
    frame_skip: 1
nominal:
  beta: 0.85                      # -    beta_n from the engineer's flow test
  alpha: 1.1999                   # -    alpha_n, Table 2's nominal
  dead_volume_left: 2.5e-5        # m^3  estimated from the tubing drawing
  dead_volume_right: 2.5e-5       # m^3
