# Design 1 gains tuned for preset 'paper_rig' by `pneumatic-force tune --preset paper_rig --plants 2 --seed 31000000 --scenarios all --adaptive`
# (procedure: baselines/tuning.py, docs/benchmark.md). Read by the benchmark's design1_adaptive.
format: pneumatic-force design1_tuned gains
preset: paper_rig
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
procedure: 'baselines/tuning.py (docs/benchmark.md, design1_tuned): two-stage grid, worst-row criterion with tolerance
  0.02, mean rms ratio as tie-break'
gains:
  K:
  - 3982.72
  - 74.9
  kappa_rel: 0.5
  h_min: 1000.0
score:
  worst_ratio: 1.0065
  mean_rms_ratio: 0.7458
paper_gains_score:
  worst_ratio: 1.0284
  mean_rms_ratio: 0.7598
design1_mean_rms_N: 3.0507
candidates_evaluated: 40
best_candidates:
- name: K3982.7_74.9_k0.5
  worst_ratio: 1.0065
  mean_rms_ratio: 0.7458
- name: K2844.8_74.9_k0.5
  worst_ratio: 1.0065
  mean_rms_ratio: 0.7461
- name: K1991.4_74.9_k0.5
  worst_ratio: 1.0063
  mean_rms_ratio: 0.747
- name: K1422.4_74.9_k0.5
  worst_ratio: 1.0061
  mean_rms_ratio: 0.7487
- name: K2844.8_74.9_k0.25
  worst_ratio: 1.012
  mean_rms_ratio: 0.7503
- name: K711.2_74.9_k0.5
  worst_ratio: 1.0056
  mean_rms_ratio: 0.7529
- name: K1991.4_93.6_k0.5
  worst_ratio: 0.9953
  mean_rms_ratio: 0.7543
- name: K2844.8_93.6_k0.5
  worst_ratio: 0.9955
  mean_rms_ratio: 0.7544
winner_rows:
  sine_75N_1Hz:
    rms_N: 1.8183
    peak_N: 7.4226
    design1_rms_N: 2.647
    design1_peak_N: 9.4169
  sine_80N_1Hz:
    rms_N: 1.819
    peak_N: 7.4172
    design1_rms_N: 2.6923
    design1_peak_N: 9.6397
  sine_85N_1Hz:
    rms_N: 1.8196
    peak_N: 7.3671
    design1_rms_N: 2.7222
    design1_peak_N: 9.8326
  sine_90N_1Hz:
    rms_N: 1.8203
    peak_N: 7.3244
    design1_rms_N: 2.7383
    design1_peak_N: 9.9807
  sine_95N_1Hz:
    rms_N: 1.8214
    peak_N: 7.3273
    design1_rms_N: 2.7429
    design1_peak_N: 10.0839
  sine_100N_1Hz:
    rms_N: 1.8231
    peak_N: 7.3551
    design1_rms_N: 2.7381
    design1_peak_N: 10.1498
  sine_90N_0.5Hz:
    rms_N: 1.8364
    peak_N: 7.3681
    design1_rms_N: 2.4261
    design1_peak_N: 9.5023
  sine_90N_1.5Hz:
    rms_N: 1.8245
    peak_N: 7.5543
    design1_rms_N: 2.8121
    design1_peak_N: 10.0173
  sine_90N_2Hz:
    rms_N: 1.8302
    peak_N: 7.7379
    design1_rms_N: 2.7873
    design1_peak_N: 9.8092
  sine_90N_2.5Hz:
    rms_N: 1.838
    peak_N: 7.7417
    design1_rms_N: 2.7433
    design1_peak_N: 10.268
  sine_90N_3Hz:
    rms_N: 1.8506
    peak_N: 7.8207
    design1_rms_N: 2.7047
    design1_peak_N: 9.8268
  triangle_90N_1Hz:
    rms_N: 1.8253
    peak_N: 7.493
    design1_rms_N: 2.5423
    design1_peak_N: 9.1676
  tooth_90N_1Hz:
    rms_N: 16.5884
    peak_N: 183.5032
    design1_rms_N: 16.4804
    design1_peak_N: 184.8259
  sine_90N_4Hz:
    rms_N: 1.9056
    peak_N: 8.0819
    design1_rms_N: 2.9875
    design1_peak_N: 13.2208
  sine_90N_5Hz:
    rms_N: 2.3321
    peak_N: 11.3614
    design1_rms_N: 4.0546
    design1_peak_N: 15.4063
  sine_20N_1Hz:
    rms_N: 1.8154
    peak_N: 7.5226
    design1_rms_N: 1.8652
    design1_peak_N: 7.848
  sine_50N_2Hz:
    rms_N: 1.8233
    peak_N: 7.7747
    design1_rms_N: 2.5232
    design1_peak_N: 9.6432
  sine_150N_1Hz:
    rms_N: 1.897
    peak_N: 8.1234
    design1_rms_N: 2.7367
    design1_peak_N: 11.5095
  chirp_90N_0.5to5Hz:
    rms_N: 1.9272
    peak_N: 8.5265
    design1_rms_N: 3.0893
    design1_peak_N: 13.8234
  step_up_60N_1.5s:
    rms_N: 3.5009
    peak_N: 63.9252
    design1_rms_N: 3.6382
    design1_peak_N: 63.8953
  step_down_60N_1.5s:
    rms_N: 3.4847
    peak_N: 63.2452
    design1_rms_N: 3.6294
    design1_peak_N: 63.3199
  random_80N_3Hz:
    rms_N: 1.8174
    peak_N: 7.701
    design1_rms_N: 2.094
    design1_peak_N: 8.9265
  random_120N_5Hz:
    rms_N: 1.8269
    peak_N: 7.5608
    design1_rms_N: 2.4197
    design1_peak_N: 9.0453
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 1.8171
    peak_N: 7.4937
    design1_rms_N: 1.9921
    design1_peak_N: 8.3133
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 1.8159
    peak_N: 7.5394
    design1_rms_N: 2.0436
    design1_peak_N: 8.7356
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 2.1374
    peak_N: 14.128
    design1_rms_N: 3.0405
    design1_peak_N: 26.8565
  start_left_sine_90N_1Hz:
    rms_N: 1.8416
    peak_N: 7.4326
    design1_rms_N: 2.6573
    design1_peak_N: 10.0255
  start_right_sine_90N_0.5Hz:
    rms_N: 1.8332
    peak_N: 7.3756
    design1_rms_N: 2.3796
    design1_peak_N: 9.5172
  load_const_40N_sine_90N_1Hz:
    rms_N: 2.0806
    peak_N: 12.6346
    design1_rms_N: 2.7869
    design1_peak_N: 12.3238
  load_const_-40N_sine_90N_1Hz:
    rms_N: 2.0609
    peak_N: 13.9434
    design1_rms_N: 2.6647
    design1_peak_N: 17.205
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 1.8257
    peak_N: 7.4997
    design1_rms_N: 2.666
    design1_peak_N: 9.9732
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 1.8178
    peak_N: 7.5147
    design1_rms_N: 2.7848
    design1_peak_N: 9.749
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 1.8242
    peak_N: 7.4829
    design1_rms_N: 2.7418
    design1_peak_N: 9.8748
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 1.8226
    peak_N: 7.4788
    design1_rms_N: 1.9936
    design1_peak_N: 8.2983
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 1.842
    peak_N: 7.7668
    design1_rms_N: 2.3156
    design1_peak_N: 9.221
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 1.8153
    peak_N: 7.4997
    design1_rms_N: 2.4003
    design1_peak_N: 9.2933
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 1.817
    peak_N: 7.567
    design1_rms_N: 2.5932
    design1_peak_N: 10.1003
wall_time_s: 73.8
code_commit: a09afddd35319f612d304fd2350ad1300fd8c352
