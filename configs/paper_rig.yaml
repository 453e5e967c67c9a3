# The paper's rig (Table 2 values and MODEL.md assumptions are the PlantParams defaults).
# No randomization: every reset gives the same plant; the reference is the paper's 90 N, 1 Hz sine.
default:
  plant: {}
  randomize: {}
  reference:
    kinds: [sine]
    amplitude: 90.0
    frequency: 1.0
  env:
    frame_skip: 1
