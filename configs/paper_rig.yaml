# The paper's rig: Table 2 values and the assumptions of docs/model.md sec. 10 are the PlantParams defaults;
# the values below are the rig-specific choices of this preset, each a physically meaningful
# parameter that the paper does not pin down. They were chosen with
# `python scripts/calibrate_paper_rig.py` (a grid over these knobs, scored on the paper's
# Tables 3 and 4); docs/benchmark.md reports how close the preset lands and where it misses.
# No randomization: every reset gives the same plant; the reference is the paper's 90 N, 1 Hz sine.
default:
  plant:
    # True lumped flow coefficient beta = alpha C_d sqrt(tau) of this rig: unknown in the paper
    # beyond Table 2's interval [0.075, 1.3297]; 1.15 (beta~ = 1.64 against the controllers'
    # nominal 0.7023) means the valve passes more air than the nominal model assumes.
    beta: 1.15
    # SDE-10 pressure sensor + PCI-6052E noise, 1 sigma: 2.6 kPa = 0.26 % of the 10 bar span
    # (docs/model.md sec. 10 assumes 1 kPa).
    pressure_noise: 2600.0
    # The paper gives friction only as approximate ("f_s ~ 60 N, f_c ~ 40 N, sigma_2 ~ 150 N s/m",
    # "quite higher and variational"); this preset uses values about 20-27 % lower.
    static_friction: 52.0
    coulomb_friction: 32.0
    viscous_friction: 110.0
  randomize: {}
  reference:
    kinds: [sine]
    amplitude: 90.0
    frequency: 1.0
  env:
    frame_skip: 1
