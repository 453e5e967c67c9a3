# Design 1 gains tuned for preset 'wide_full' by `pneumatic-force tune --preset wide_full --plants 6 --seed 31000000 --scenarios all --adaptive`
# (procedure: evaluation/tuning.py, docs/benchmark.md). Read by the benchmark's design1_adaptive.
format: pneumatic-force design1_tuned gains
preset: wide_full
preset_sha256: 20040f20fe0560953e081c599e507a3aacc81ad0cf4cc2c0a2d72de198454107
command:
- pneumatic-force
- tune
- --preset
- wide_full
- --plants
- '6'
- --seed
- '31000000'
- --scenarios
- all
- --adaptive
adaptive: true
seed: 31000000
n_plants: 6
scenarios: all
n_scenarios: 37
nominal: 'wide_full.yaml: its plant with Table 2''s alpha_n, beta_n (no nominal block): alpha_n 1.1999, beta_n 0.7023,
  S_l 0.00049 m^2, S_r 0.00049 m^2, L 0.5 m, P_s 608 kPa, V_d 1.5e-05/1.5e-05 m^3, W 0.005 m, u_max 0.002 m'
procedure: 'evaluation/tuning.py (docs/benchmark.md, design1_tuned): two-stage grid, worst-row criterion with tolerance
  0.02, mean rms ratio as tie-break'
gains:
  K:
  - 1991.36
  - 93.625
  kappa_rel: 0.5
  h_min: 1000.0
score:
  worst_ratio: 0.9909
  mean_rms_ratio: 0.7034
paper_gains_score:
  worst_ratio: 0.9915
  mean_rms_ratio: 0.7235
design1_mean_rms_N: 9.4799
candidates_evaluated: 40
best_candidates:
- name: K1991.4_93.6_k0.5
  worst_ratio: 0.9909
  mean_rms_ratio: 0.7034
- name: K2844.8_93.6_k0.5
  worst_ratio: 0.9965
  mean_rms_ratio: 0.7035
- name: K3982.7_93.6_k0.5
  worst_ratio: 1.0019
  mean_rms_ratio: 0.7048
- name: K1991.4_74.9_k0.5
  worst_ratio: 0.9921
  mean_rms_ratio: 0.7055
- name: K2844.8_74.9_k0.5
  worst_ratio: 0.9911
  mean_rms_ratio: 0.7059
- name: K3982.7_74.9_k0.5
  worst_ratio: 0.9889
  mean_rms_ratio: 0.7064
- name: K1422.4_74.9_k0.5
  worst_ratio: 0.993
  mean_rms_ratio: 0.7075
- name: K2844.8_74.9_k0.25
  worst_ratio: 0.9982
  mean_rms_ratio: 0.7112
winner_rows:
  sine_75N_1Hz:
    rms_N: 5.3202
    peak_N: 16.9344
    design1_rms_N: 8.9751
    design1_peak_N: 23.0665
  sine_80N_1Hz:
    rms_N: 5.7814
    peak_N: 17.4388
    design1_rms_N: 8.2663
    design1_peak_N: 21.2353
  sine_85N_1Hz:
    rms_N: 6.2667
    peak_N: 18.6576
    design1_rms_N: 8.6265
    design1_peak_N: 22.1332
  sine_90N_1Hz:
    rms_N: 6.7473
    peak_N: 19.3463
    design1_rms_N: 9.0034
    design1_peak_N: 22.9219
  sine_95N_1Hz:
    rms_N: 7.2592
    peak_N: 20.862
    design1_rms_N: 9.396
    design1_peak_N: 23.7071
  sine_100N_1Hz:
    rms_N: 7.8048
    peak_N: 22.3726
    design1_rms_N: 9.8199
    design1_peak_N: 24.6508
  sine_90N_0.5Hz:
    rms_N: 4.3385
    peak_N: 12.4942
    design1_rms_N: 7.2063
    design1_peak_N: 18.0737
  sine_90N_1.5Hz:
    rms_N: 8.0671
    peak_N: 23.3498
    design1_rms_N: 10.1301
    design1_peak_N: 24.3155
  sine_90N_2Hz:
    rms_N: 8.7774
    peak_N: 20.9324
    design1_rms_N: 10.6489
    design1_peak_N: 23.5501
  sine_90N_2.5Hz:
    rms_N: 9.6243
    peak_N: 20.9455
    design1_rms_N: 10.9433
    design1_peak_N: 22.795
  sine_90N_3Hz:
    rms_N: 10.2516
    peak_N: 20.6191
    design1_rms_N: 11.305
    design1_peak_N: 22.1636
  triangle_90N_1Hz:
    rms_N: 5.0485
    peak_N: 18.171
    design1_rms_N: 7.7257
    design1_peak_N: 22.0049
  tooth_90N_1Hz:
    rms_N: 22.9033
    peak_N: 181.642
    design1_rms_N: 23.2996
    design1_peak_N: 179.1113
  sine_90N_4Hz:
    rms_N: 11.068
    peak_N: 21.7359
    design1_rms_N: 11.8991
    design1_peak_N: 23.282
  sine_90N_5Hz:
    rms_N: 12.6401
    peak_N: 25.6779
    design1_rms_N: 12.7563
    design1_peak_N: 24.9491
  sine_20N_1Hz:
    rms_N: 1.0477
    peak_N: 4.3678
    design1_rms_N: 3.1812
    design1_peak_N: 9.0579
  sine_50N_2Hz:
    rms_N: 4.3541
    peak_N: 13.9978
    design1_rms_N: 6.6546
    design1_peak_N: 15.603
  sine_150N_1Hz:
    rms_N: 13.7119
    peak_N: 33.194
    design1_rms_N: 15.2446
    design1_peak_N: 35.1789
  chirp_90N_0.5to5Hz:
    rms_N: 10.3706
    peak_N: 22.119
    design1_rms_N: 11.7168
    design1_peak_N: 25.6208
  step_up_60N_1.5s:
    rms_N: 4.3934
    peak_N: 61.8727
    design1_rms_N: 5.5619
    design1_peak_N: 62.2339
  step_down_60N_1.5s:
    rms_N: 4.3274
    peak_N: 61.5539
    design1_rms_N: 5.9113
    design1_peak_N: 61.8428
  random_80N_3Hz:
    rms_N: 1.6784
    peak_N: 7.0547
    design1_rms_N: 3.9564
    design1_peak_N: 9.919
  random_120N_5Hz:
    rms_N: 4.8362
    peak_N: 16.7363
    design1_rms_N: 7.6036
    design1_peak_N: 22.7687
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 1.5838
    peak_N: 13.7188
    design1_rms_N: 6.4539
    design1_peak_N: 21.4174
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 3.8507
    peak_N: 13.8723
    design1_rms_N: 5.3413
    design1_peak_N: 14.4608
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 6.1697
    peak_N: 28.0429
    design1_rms_N: 11.3746
    design1_peak_N: 30.4997
  start_left_sine_90N_1Hz:
    rms_N: 4.7934
    peak_N: 13.7263
    design1_rms_N: 9.7223
    design1_peak_N: 22.0227
  start_right_sine_90N_0.5Hz:
    rms_N: 4.6168
    peak_N: 12.521
    design1_rms_N: 7.3058
    design1_peak_N: 18.4819
  load_const_40N_sine_90N_1Hz:
    rms_N: 7.2605
    peak_N: 20.4941
    design1_rms_N: 9.684
    design1_peak_N: 25.6861
  load_const_-40N_sine_90N_1Hz:
    rms_N: 2.7129
    peak_N: 20.3005
    design1_rms_N: 12.7645
    design1_peak_N: 37.8168
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 6.3286
    peak_N: 14.9927
    design1_rms_N: 9.2419
    design1_peak_N: 19.4427
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 7.5863
    peak_N: 20.4509
    design1_rms_N: 9.6923
    design1_peak_N: 22.3452
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 9.1164
    peak_N: 19.5324
    design1_rms_N: 10.5755
    design1_peak_N: 21.6371
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 2.4007
    peak_N: 8.772
    design1_rms_N: 5.2599
    design1_peak_N: 13.4297
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 3.6592
    peak_N: 12.559
    design1_rms_N: 5.5454
    design1_peak_N: 12.764
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 14.4876
    peak_N: 36.9434
    design1_rms_N: 16.9264
    design1_peak_N: 41.3478
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 9.6697
    peak_N: 29.432
    design1_rms_N: 11.0379
    design1_peak_N: 31.2572
wall_time_s: 159.9
code_commit: fcda8934183d83b5d6afa46a3d23a09aedf73aa1
