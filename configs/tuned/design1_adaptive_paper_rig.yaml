# Design 1 gains tuned for preset 'paper_rig' by `pneumatic-force tune --preset paper_rig --plants 2 --seed 31000000 --scenarios all --adaptive`
# (procedure: evaluation/tuning.py, docs/benchmark.md). Read by the benchmark's design1_adaptive.
format: pneumatic-force design1_tuned gains
preset: paper_rig
preset_sha256: c8448acd4926520a007b1adb2d4d7b28f40dfae291a3aaa2aa7d088bfb38540a
command:
- pneumatic-force
- tune
- --preset
- paper_rig
- --plants
- '2'
- --seed
- '31000000'
- --scenarios
- all
- --adaptive
adaptive: true
seed: 31000000
n_plants: 2
scenarios: all
n_scenarios: 37
nominal: 'paper_rig.yaml: its plant with Table 2''s alpha_n, beta_n (no nominal block): alpha_n 1.1999, beta_n 0.7023,
  S_l 0.00049 m^2, S_r 0.00049 m^2, L 0.5 m, P_s 608 kPa, V_d 1.5e-05/1.5e-05 m^3, W 0.005 m, u_max 0.002 m'
procedure: 'evaluation/tuning.py (docs/benchmark.md, design1_tuned): two-stage grid, worst-row criterion with tolerance
  0.02, mean rms ratio as tie-break'
gains:
  K:
  - 2844.8
  - 74.9
  kappa_rel: 0.5
  h_min: 1000.0
score:
  worst_ratio: 1.0145
  mean_rms_ratio: 0.7451
paper_gains_score:
  worst_ratio: 1.0079
  mean_rms_ratio: 0.7486
design1_mean_rms_N: 3.0507
candidates_evaluated: 40
best_candidates:
- name: K2844.8_74.9_k0.5
  worst_ratio: 1.0145
  mean_rms_ratio: 0.7451
- name: K3982.7_74.9_k0.5
  worst_ratio: 1.0143
  mean_rms_ratio: 0.7452
- name: K1991.4_74.9_k0.5
  worst_ratio: 1.0145
  mean_rms_ratio: 0.7453
- name: K1422.4_74.9_k0.5
  worst_ratio: 1.0143
  mean_rms_ratio: 0.7459
- name: K711.2_74.9_k0.5
  worst_ratio: 1.0136
  mean_rms_ratio: 0.7472
- name: K355.6_74.9_k0.5
  worst_ratio: 1.0113
  mean_rms_ratio: 0.7482
- name: K177.8_74.9_k0.5
  worst_ratio: 1.0079
  mean_rms_ratio: 0.7486
- name: K1991.4_93.6_k0.5
  worst_ratio: 1.0008
  mean_rms_ratio: 0.7499
winner_rows:
  sine_75N_1Hz:
    rms_N: 1.8183
    peak_N: 7.4076
    design1_rms_N: 2.647
    design1_peak_N: 9.4169
  sine_80N_1Hz:
    rms_N: 1.8192
    peak_N: 7.4172
    design1_rms_N: 2.6923
    design1_peak_N: 9.6397
  sine_85N_1Hz:
    rms_N: 1.82
    peak_N: 7.3746
    design1_rms_N: 2.7222
    design1_peak_N: 9.8326
  sine_90N_1Hz:
    rms_N: 1.8208
    peak_N: 7.3618
    design1_rms_N: 2.7383
    design1_peak_N: 9.9807
  sine_95N_1Hz:
    rms_N: 1.8221
    peak_N: 7.3482
    design1_rms_N: 2.7429
    design1_peak_N: 10.0839
  sine_100N_1Hz:
    rms_N: 1.8238
    peak_N: 7.3421
    design1_rms_N: 2.7381
    design1_peak_N: 10.1498
  sine_90N_0.5Hz:
    rms_N: 1.8363
    peak_N: 7.4055
    design1_rms_N: 2.4261
    design1_peak_N: 9.5023
  sine_90N_1.5Hz:
    rms_N: 1.8257
    peak_N: 7.5319
    design1_rms_N: 2.8121
    design1_peak_N: 10.0173
  sine_90N_2Hz:
    rms_N: 1.832
    peak_N: 7.708
    design1_rms_N: 2.7873
    design1_peak_N: 9.8092
  sine_90N_2.5Hz:
    rms_N: 1.8402
    peak_N: 7.7044
    design1_rms_N: 2.7433
    design1_peak_N: 10.268
  sine_90N_3Hz:
    rms_N: 1.8528
    peak_N: 7.858
    design1_rms_N: 2.7047
    design1_peak_N: 9.8268
  triangle_90N_1Hz:
    rms_N: 1.8251
    peak_N: 7.4706
    design1_rms_N: 2.5423
    design1_peak_N: 9.1676
  tooth_90N_1Hz:
    rms_N: 16.7197
    peak_N: 183.5107
    design1_rms_N: 16.4804
    design1_peak_N: 184.8259
  sine_90N_4Hz:
    rms_N: 1.9006
    peak_N: 8.083
    design1_rms_N: 2.9875
    design1_peak_N: 13.2208
  sine_90N_5Hz:
    rms_N: 2.2132
    peak_N: 10.6067
    design1_rms_N: 4.0546
    design1_peak_N: 15.4063
  sine_20N_1Hz:
    rms_N: 1.8139
    peak_N: 7.5226
    design1_rms_N: 1.8652
    design1_peak_N: 7.848
  sine_50N_2Hz:
    rms_N: 1.8244
    peak_N: 7.7597
    design1_rms_N: 2.5232
    design1_peak_N: 9.6432
  sine_150N_1Hz:
    rms_N: 1.8941
    peak_N: 8.0262
    design1_rms_N: 2.7367
    design1_peak_N: 11.5095
  chirp_90N_0.5to5Hz:
    rms_N: 1.9165
    peak_N: 8.3845
    design1_rms_N: 3.0893
    design1_peak_N: 13.8234
  step_up_60N_1.5s:
    rms_N: 3.5093
    peak_N: 63.9102
    design1_rms_N: 3.6382
    design1_peak_N: 63.8953
  step_down_60N_1.5s:
    rms_N: 3.4955
    peak_N: 63.2526
    design1_rms_N: 3.6294
    design1_peak_N: 63.3199
  random_80N_3Hz:
    rms_N: 1.8177
    peak_N: 7.7234
    design1_rms_N: 2.094
    design1_peak_N: 8.9265
  random_120N_5Hz:
    rms_N: 1.8309
    peak_N: 7.5459
    design1_rms_N: 2.4197
    design1_peak_N: 9.0453
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 1.8131
    peak_N: 7.4638
    design1_rms_N: 1.9921
    design1_peak_N: 8.3133
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 1.815
    peak_N: 7.532
    design1_rms_N: 2.0436
    design1_peak_N: 8.7356
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 2.1675
    peak_N: 14.0458
    design1_rms_N: 3.0405
    design1_peak_N: 26.8565
  start_left_sine_90N_1Hz:
    rms_N: 1.8437
    peak_N: 7.4849
    design1_rms_N: 2.6573
    design1_peak_N: 10.0255
  start_right_sine_90N_0.5Hz:
    rms_N: 1.8328
    peak_N: 7.4129
    design1_rms_N: 2.3796
    design1_peak_N: 9.5172
  load_const_40N_sine_90N_1Hz:
    rms_N: 2.0887
    peak_N: 13.1951
    design1_rms_N: 2.7869
    design1_peak_N: 12.3238
  load_const_-40N_sine_90N_1Hz:
    rms_N: 2.0488
    peak_N: 13.8388
    design1_rms_N: 2.6647
    design1_peak_N: 17.205
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 1.8267
    peak_N: 7.4699
    design1_rms_N: 2.666
    design1_peak_N: 9.9732
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 1.8174
    peak_N: 7.5147
    design1_rms_N: 2.7848
    design1_peak_N: 9.749
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 1.8252
    peak_N: 7.5135
    design1_rms_N: 2.7418
    design1_peak_N: 9.8748
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 1.8135
    peak_N: 7.5012
    design1_rms_N: 1.9936
    design1_peak_N: 8.2983
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 1.8152
    peak_N: 7.5501
    design1_rms_N: 2.3156
    design1_peak_N: 9.221
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 1.8144
    peak_N: 7.4997
    design1_rms_N: 2.4003
    design1_peak_N: 9.2933
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 1.817
    peak_N: 7.5521
    design1_rms_N: 2.5932
    design1_peak_N: 10.1003
wall_time_s: 64.6
code_commit: fcda8934183d83b5d6afa46a3d23a09aedf73aa1
