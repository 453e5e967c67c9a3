# Design 1 gains tuned for preset 'paper_rig' by `pneumatic-force tune --preset paper_rig --plants 2 --seed 31000000 --scenarios all`
# (procedure: evaluation/tuning.py, docs/benchmark.md). Read by the benchmark's design1_tuned.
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
  - 1422.4
  - 74.9
  kappa_rel: 0.5
  h_min: 1000.0
score:
  worst_ratio: 1.0187
  mean_rms_ratio: 0.8439
paper_gains_score:
  worst_ratio: 1.0
  mean_rms_ratio: 1.0
design1_mean_rms_N: 3.0507
candidates_evaluated: 40
best_candidates:
- name: K1422.4_74.9_k0.5
  worst_ratio: 1.0187
  mean_rms_ratio: 0.8439
- name: K995.7_74.9_k0.5
  worst_ratio: 1.012
  mean_rms_ratio: 0.8713
- name: K711.2_74.9_k0.5
  worst_ratio: 1.0075
  mean_rms_ratio: 0.902
- name: K355.6_74.9_k0.5
  worst_ratio: 1.0023
  mean_rms_ratio: 0.9634
- name: K177.8_74.9_k0.5
  worst_ratio: 1.0
  mean_rms_ratio: 1.0
- name: K2844.8_74.9_k0.5
  worst_ratio: 1.0406
  mean_rms_ratio: 0.8118
- name: K1991.4_59.9_k0.5
  worst_ratio: 1.1058
  mean_rms_ratio: 0.8235
- name: K1991.4_74.9_k0.5
  worst_ratio: 1.0276
  mean_rms_ratio: 0.825
winner_rows:
  sine_75N_1Hz:
    rms_N: 1.9683
    peak_N: 7.9062
    design1_rms_N: 2.647
    design1_peak_N: 9.4169
  sine_80N_1Hz:
    rms_N: 1.9787
    peak_N: 8.0717
    design1_rms_N: 2.6923
    design1_peak_N: 9.6397
  sine_85N_1Hz:
    rms_N: 1.9868
    peak_N: 8.2221
    design1_rms_N: 2.7222
    design1_peak_N: 9.8326
  sine_90N_1Hz:
    rms_N: 1.9927
    peak_N: 8.3651
    design1_rms_N: 2.7383
    design1_peak_N: 9.9807
  sine_95N_1Hz:
    rms_N: 1.997
    peak_N: 8.5156
    design1_rms_N: 2.7429
    design1_peak_N: 10.0839
  sine_100N_1Hz:
    rms_N: 2.0008
    peak_N: 8.6287
    design1_rms_N: 2.7381
    design1_peak_N: 10.1498
  sine_90N_0.5Hz:
    rms_N: 1.9173
    peak_N: 8.6191
    design1_rms_N: 2.4261
    design1_peak_N: 9.5023
  sine_90N_1.5Hz:
    rms_N: 2.1348
    peak_N: 9.1128
    design1_rms_N: 2.8121
    design1_peak_N: 10.0173
  sine_90N_2Hz:
    rms_N: 2.2579
    peak_N: 9.748
    design1_rms_N: 2.7873
    design1_peak_N: 9.8092
  sine_90N_2.5Hz:
    rms_N: 2.3504
    peak_N: 9.4847
    design1_rms_N: 2.7433
    design1_peak_N: 10.268
  sine_90N_3Hz:
    rms_N: 2.423
    peak_N: 9.2116
    design1_rms_N: 2.7047
    design1_peak_N: 9.8268
  triangle_90N_1Hz:
    rms_N: 1.9802
    peak_N: 7.6208
    design1_rms_N: 2.5423
    design1_peak_N: 9.1676
  tooth_90N_1Hz:
    rms_N: 16.401
    peak_N: 183.6601
    design1_rms_N: 16.4804
    design1_peak_N: 184.8259
  sine_90N_4Hz:
    rms_N: 2.9371
    peak_N: 13.7342
    design1_rms_N: 2.9875
    design1_peak_N: 13.2208
  sine_90N_5Hz:
    rms_N: 4.0727
    peak_N: 15.5707
    design1_rms_N: 4.0546
    design1_peak_N: 15.4063
  sine_20N_1Hz:
    rms_N: 1.8203
    peak_N: 7.53
    design1_rms_N: 1.8652
    design1_peak_N: 7.848
  sine_50N_2Hz:
    rms_N: 2.1019
    peak_N: 9.3144
    design1_rms_N: 2.5232
    design1_peak_N: 9.6432
  sine_150N_1Hz:
    rms_N: 2.3899
    peak_N: 12.1671
    design1_rms_N: 2.7367
    design1_peak_N: 11.5095
  chirp_90N_0.5to5Hz:
    rms_N: 2.9349
    peak_N: 14.5468
    design1_rms_N: 3.0893
    design1_peak_N: 13.8234
  step_up_60N_1.5s:
    rms_N: 3.7063
    peak_N: 63.8953
    design1_rms_N: 3.6382
    design1_peak_N: 63.8953
  step_down_60N_1.5s:
    rms_N: 3.6942
    peak_N: 63.2825
    design1_rms_N: 3.6294
    design1_peak_N: 63.3199
  random_80N_3Hz:
    rms_N: 1.9009
    peak_N: 8.4109
    design1_rms_N: 2.094
    design1_peak_N: 8.9265
  random_120N_5Hz:
    rms_N: 2.1066
    peak_N: 8.7237
    design1_rms_N: 2.4197
    design1_peak_N: 9.0453
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 1.8362
    peak_N: 7.5311
    design1_rms_N: 1.9921
    design1_peak_N: 8.3133
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 1.8479
    peak_N: 8.029
    design1_rms_N: 2.0436
    design1_peak_N: 8.7356
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 2.7387
    peak_N: 23.975
    design1_rms_N: 3.0405
    design1_peak_N: 26.8565
  start_left_sine_90N_1Hz:
    rms_N: 2.0363
    peak_N: 9.3142
    design1_rms_N: 2.6573
    design1_peak_N: 10.0255
  start_right_sine_90N_0.5Hz:
    rms_N: 1.9164
    peak_N: 8.6191
    design1_rms_N: 2.3796
    design1_peak_N: 9.5172
  load_const_40N_sine_90N_1Hz:
    rms_N: 2.1491
    peak_N: 12.9738
    design1_rms_N: 2.7869
    design1_peak_N: 12.3238
  load_const_-40N_sine_90N_1Hz:
    rms_N: 2.0984
    peak_N: 14.1776
    design1_rms_N: 2.6647
    design1_peak_N: 17.205
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 2.0169
    peak_N: 8.031
    design1_rms_N: 2.666
    design1_peak_N: 9.9732
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 1.9841
    peak_N: 7.8808
    design1_rms_N: 2.7848
    design1_peak_N: 9.749
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 2.2569
    peak_N: 8.9308
    design1_rms_N: 2.7418
    design1_peak_N: 9.8748
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 1.8363
    peak_N: 7.561
    design1_rms_N: 1.9936
    design1_peak_N: 8.2983
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 2.0083
    peak_N: 8.5009
    design1_rms_N: 2.3156
    design1_peak_N: 9.221
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 1.8922
    peak_N: 7.6158
    design1_rms_N: 2.4003
    design1_peak_N: 9.2933
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 2.0328
    peak_N: 8.6743
    design1_rms_N: 2.5932
    design1_peak_N: 10.1003
wall_time_s: 301.3
code_commit: 755aad79687c02e3cf588501e9ddffe5e08ca6b9
