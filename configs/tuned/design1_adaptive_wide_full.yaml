# Design 1 gains tuned for preset 'wide_full' by `pneumatic-force tune --preset wide_full --plants 6 --seed 31000000 --scenarios all --adaptive`
# (procedure: baselines/tuning.py, docs/benchmark.md). Read by the benchmark's design1_adaptive.
format: pneumatic-force design1_tuned gains
preset: wide_full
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
procedure: 'baselines/tuning.py (docs/benchmark.md, design1_tuned): two-stage grid, worst-row criterion with tolerance
  0.02, mean rms ratio as tie-break'
gains:
  K:
  - 2844.8
  - 93.625
  kappa_rel: 0.5
  h_min: 1000.0
score:
  worst_ratio: 1.0052
  mean_rms_ratio: 0.7017
paper_gains_score:
  worst_ratio: 0.9917
  mean_rms_ratio: 0.7222
design1_mean_rms_N: 9.4799
candidates_evaluated: 40
best_candidates:
- name: K2844.8_93.6_k0.5
  worst_ratio: 1.0052
  mean_rms_ratio: 0.7017
- name: K1991.4_93.6_k0.5
  worst_ratio: 0.9996
  mean_rms_ratio: 0.7028
- name: K3982.7_74.9_k0.5
  worst_ratio: 0.9893
  mean_rms_ratio: 0.7035
- name: K2844.8_74.9_k0.5
  worst_ratio: 0.9913
  mean_rms_ratio: 0.704
- name: K1991.4_74.9_k0.5
  worst_ratio: 0.9923
  mean_rms_ratio: 0.7055
- name: K1422.4_74.9_k0.5
  worst_ratio: 0.9929
  mean_rms_ratio: 0.7077
- name: K2844.8_74.9_k0.25
  worst_ratio: 0.9984
  mean_rms_ratio: 0.7093
- name: K3982.7_59.9_k0.5
  worst_ratio: 1.0016
  mean_rms_ratio: 0.711
winner_rows:
  sine_75N_1Hz:
    rms_N: 5.3277
    peak_N: 16.6151
    design1_rms_N: 8.9751
    design1_peak_N: 23.0665
  sine_80N_1Hz:
    rms_N: 5.789
    peak_N: 17.374
    design1_rms_N: 8.2663
    design1_peak_N: 21.2353
  sine_85N_1Hz:
    rms_N: 6.2782
    peak_N: 18.6134
    design1_rms_N: 8.6265
    design1_peak_N: 22.1332
  sine_90N_1Hz:
    rms_N: 6.7649
    peak_N: 19.593
    design1_rms_N: 9.0034
    design1_peak_N: 22.9219
  sine_95N_1Hz:
    rms_N: 7.2659
    peak_N: 21.0089
    design1_rms_N: 9.396
    design1_peak_N: 23.7071
  sine_100N_1Hz:
    rms_N: 7.8047
    peak_N: 22.2954
    design1_rms_N: 9.8199
    design1_peak_N: 24.6508
  sine_90N_0.5Hz:
    rms_N: 4.311
    peak_N: 12.4294
    design1_rms_N: 7.2063
    design1_peak_N: 18.0737
  sine_90N_1.5Hz:
    rms_N: 8.0606
    peak_N: 23.2825
    design1_rms_N: 10.1301
    design1_peak_N: 24.3155
  sine_90N_2Hz:
    rms_N: 8.7472
    peak_N: 20.9017
    design1_rms_N: 10.6489
    design1_peak_N: 23.5501
  sine_90N_2.5Hz:
    rms_N: 9.4821
    peak_N: 21.1178
    design1_rms_N: 10.9433
    design1_peak_N: 22.795
  sine_90N_3Hz:
    rms_N: 10.1051
    peak_N: 20.6148
    design1_rms_N: 11.305
    design1_peak_N: 22.1636
  triangle_90N_1Hz:
    rms_N: 5.0376
    peak_N: 18.0713
    design1_rms_N: 7.7257
    design1_peak_N: 22.0049
  tooth_90N_1Hz:
    rms_N: 22.8858
    peak_N: 181.6445
    design1_rms_N: 23.2996
    design1_peak_N: 179.1113
  sine_90N_4Hz:
    rms_N: 11.0351
    peak_N: 21.6935
    design1_rms_N: 11.8991
    design1_peak_N: 23.282
  sine_90N_5Hz:
    rms_N: 12.8229
    peak_N: 26.0121
    design1_rms_N: 12.7563
    design1_peak_N: 24.9491
  sine_20N_1Hz:
    rms_N: 1.0396
    peak_N: 4.3551
    design1_rms_N: 3.1812
    design1_peak_N: 9.0579
  sine_50N_2Hz:
    rms_N: 4.3586
    peak_N: 14.08
    design1_rms_N: 6.6546
    design1_peak_N: 15.603
  sine_150N_1Hz:
    rms_N: 13.7679
    peak_N: 33.5662
    design1_rms_N: 15.2446
    design1_peak_N: 35.1789
  chirp_90N_0.5to5Hz:
    rms_N: 10.357
    peak_N: 22.3035
    design1_rms_N: 11.7168
    design1_peak_N: 25.6208
  step_up_60N_1.5s:
    rms_N: 4.6106
    peak_N: 61.8353
    design1_rms_N: 5.5619
    design1_peak_N: 62.2339
  step_down_60N_1.5s:
    rms_N: 4.4075
    peak_N: 61.5912
    design1_rms_N: 5.9113
    design1_peak_N: 61.8428
  random_80N_3Hz:
    rms_N: 1.6579
    peak_N: 6.9227
    design1_rms_N: 3.9564
    design1_peak_N: 9.919
  random_120N_5Hz:
    rms_N: 4.8143
    peak_N: 16.6708
    design1_rms_N: 7.6036
    design1_peak_N: 22.7687
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 1.16
    peak_N: 7.2102
    design1_rms_N: 6.4539
    design1_peak_N: 21.4174
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 3.8785
    peak_N: 13.8633
    design1_rms_N: 5.3413
    design1_peak_N: 14.4608
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 6.1218
    peak_N: 28.02
    design1_rms_N: 11.3746
    design1_peak_N: 30.4997
  start_left_sine_90N_1Hz:
    rms_N: 4.7196
    peak_N: 13.3928
    design1_rms_N: 9.7223
    design1_peak_N: 22.0227
  start_right_sine_90N_0.5Hz:
    rms_N: 4.591
    peak_N: 12.4495
    design1_rms_N: 7.3058
    design1_peak_N: 18.4819
  load_const_40N_sine_90N_1Hz:
    rms_N: 7.2111
    peak_N: 21.0994
    design1_rms_N: 9.684
    design1_peak_N: 25.6861
  load_const_-40N_sine_90N_1Hz:
    rms_N: 2.7039
    peak_N: 20.1051
    design1_rms_N: 12.7645
    design1_peak_N: 37.8168
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 6.2831
    peak_N: 14.8333
    design1_rms_N: 9.2419
    design1_peak_N: 19.4427
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 7.6089
    peak_N: 20.4982
    design1_rms_N: 9.6923
    design1_peak_N: 22.3452
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 9.0845
    peak_N: 19.6395
    design1_rms_N: 10.5755
    design1_peak_N: 21.6371
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 2.3789
    peak_N: 8.7221
    design1_rms_N: 5.2599
    design1_peak_N: 13.4297
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 3.6886
    peak_N: 12.6586
    design1_rms_N: 5.5454
    design1_peak_N: 12.764
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 14.4339
    peak_N: 36.8441
    design1_rms_N: 16.9264
    design1_peak_N: 41.3478
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 9.677
    peak_N: 29.4632
    design1_rms_N: 11.0379
    design1_peak_N: 31.2572
wall_time_s: 176.7
code_commit: 0d4d428fa89b0d1e41baec365babbe3ece6092c1
