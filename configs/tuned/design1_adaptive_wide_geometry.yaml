# Design 1 gains tuned for preset 'wide_geometry' by `pneumatic-force tune --preset wide_geometry --plants 6 --seed 31000000 --scenarios all --adaptive`
# (procedure: evaluation/tuning.py, docs/benchmark.md). Read by the benchmark's design1_adaptive.
format: pneumatic-force design1_tuned gains
preset: wide_geometry
preset_sha256: cd80c4d68c993748760081f9ced26da678bdc1fbafbeadeac8f61a01504c1e75
command:
- pneumatic-force
- tune
- --preset
- wide_geometry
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
nominal: 'wide_geometry.yaml: its plant with Table 2''s alpha_n, beta_n (no nominal block): alpha_n 1.1999, beta_n
  0.7023, S_l 0.00049 m^2, S_r 0.00049 m^2, L 0.5 m, P_s 608 kPa, V_d 1.5e-05/1.5e-05 m^3, W 0.005 m, u_max 0.002
  m'
procedure: 'evaluation/tuning.py (docs/benchmark.md, design1_tuned): two-stage grid, worst-row criterion with tolerance
  0.02, mean rms ratio as tie-break'
gains:
  K:
  - 497.84
  - 74.9
  kappa_rel: 0.5
  h_min: 1000.0
score:
  worst_ratio: 1.0362
  mean_rms_ratio: 0.9932
paper_gains_score:
  worst_ratio: 1.0313
  mean_rms_ratio: 0.9936
design1_mean_rms_N: 54.4663
candidates_evaluated: 40
best_candidates:
- name: K497.8_74.9_k0.5
  worst_ratio: 1.0362
  mean_rms_ratio: 0.9932
- name: K497.8_93.6_k0.5
  worst_ratio: 1.0278
  mean_rms_ratio: 0.9933
- name: K355.6_74.9_k0.5
  worst_ratio: 1.0348
  mean_rms_ratio: 0.9933
- name: K355.6_93.6_k0.5
  worst_ratio: 1.0262
  mean_rms_ratio: 0.9933
- name: K248.9_93.6_k0.5
  worst_ratio: 1.0244
  mean_rms_ratio: 0.9933
- name: K2844.8_149.8_k0.5
  worst_ratio: 1.0213
  mean_rms_ratio: 0.9933
- name: K711.2_74.9_k0.5
  worst_ratio: 1.0364
  mean_rms_ratio: 0.9934
- name: K248.9_74.9_k0.5
  worst_ratio: 1.0329
  mean_rms_ratio: 0.9935
winner_rows:
  sine_75N_1Hz:
    rms_N: 52.1663
    peak_N: 72.4759
    design1_rms_N: 51.2288
    design1_peak_N: 72.4127
  sine_80N_1Hz:
    rms_N: 52.6282
    peak_N: 73.7508
    design1_rms_N: 51.661
    design1_peak_N: 73.6264
  sine_85N_1Hz:
    rms_N: 53.0524
    peak_N: 75.0254
    design1_rms_N: 52.0353
    design1_peak_N: 74.6791
  sine_90N_1Hz:
    rms_N: 53.8237
    peak_N: 77.3954
    design1_rms_N: 52.8599
    design1_peak_N: 76.3142
  sine_95N_1Hz:
    rms_N: 54.3321
    peak_N: 78.9632
    design1_rms_N: 53.245
    design1_peak_N: 77.1833
  sine_100N_1Hz:
    rms_N: 54.6927
    peak_N: 79.9045
    design1_rms_N: 53.709
    design1_peak_N: 78.6273
  sine_90N_0.5Hz:
    rms_N: 51.8002
    peak_N: 73.4687
    design1_rms_N: 51.4653
    design1_peak_N: 79.3567
  sine_90N_1.5Hz:
    rms_N: 54.8593
    peak_N: 80.4062
    design1_rms_N: 55.5039
    design1_peak_N: 83.2097
  sine_90N_2Hz:
    rms_N: 57.3583
    peak_N: 89.7713
    design1_rms_N: 57.8991
    design1_peak_N: 92.0222
  sine_90N_2.5Hz:
    rms_N: 58.0829
    peak_N: 95.1011
    design1_rms_N: 58.3563
    design1_peak_N: 95.9924
  sine_90N_3Hz:
    rms_N: 58.4722
    peak_N: 96.364
    design1_rms_N: 58.8668
    design1_peak_N: 98.0844
  triangle_90N_1Hz:
    rms_N: 52.2696
    peak_N: 75.8547
    design1_rms_N: 51.4728
    design1_peak_N: 73.5413
  tooth_90N_1Hz:
    rms_N: 59.4256
    peak_N: 202.6735
    design1_rms_N: 57.3479
    design1_peak_N: 199.6826
  sine_90N_4Hz:
    rms_N: 59.9165
    peak_N: 99.4211
    design1_rms_N: 59.7708
    design1_peak_N: 100.1932
  sine_90N_5Hz:
    rms_N: 60.4369
    peak_N: 101.1651
    design1_rms_N: 60.345
    design1_peak_N: 101.6324
  sine_20N_1Hz:
    rms_N: 44.989
    peak_N: 54.3059
    design1_rms_N: 44.7039
    design1_peak_N: 57.7284
  sine_50N_2Hz:
    rms_N: 51.8954
    peak_N: 69.87
    design1_rms_N: 52.9002
    design1_peak_N: 77.1158
  sine_150N_1Hz:
    rms_N: 56.1791
    peak_N: 88.557
    design1_rms_N: 57.0235
    design1_peak_N: 90.1403
  chirp_90N_0.5to5Hz:
    rms_N: 58.8486
    peak_N: 98.9658
    design1_rms_N: 58.8187
    design1_peak_N: 99.5038
  step_up_60N_1.5s:
    rms_N: 47.7591
    peak_N: 91.8784
    design1_rms_N: 48.4868
    design1_peak_N: 99.6491
  step_down_60N_1.5s:
    rms_N: 42.799
    peak_N: 84.2973
    design1_rms_N: 42.646
    design1_peak_N: 83.1796
  random_80N_3Hz:
    rms_N: 49.8241
    peak_N: 63.8027
    design1_rms_N: 50.1946
    design1_peak_N: 68.3574
  random_120N_5Hz:
    rms_N: 51.4172
    peak_N: 72.5809
    design1_rms_N: 52.1933
    design1_peak_N: 77.9235
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 57.3849
    peak_N: 70.6283
    design1_rms_N: 58.1287
    design1_peak_N: 74.6156
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 37.2994
    peak_N: 50.6187
    design1_rms_N: 37.3715
    design1_peak_N: 52.4519
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 58.5727
    peak_N: 80.2231
    design1_rms_N: 59.822
    design1_peak_N: 84.7188
  start_left_sine_90N_1Hz:
    rms_N: 49.6581
    peak_N: 79.2497
    design1_rms_N: 51.7989
    design1_peak_N: 85.6398
  start_right_sine_90N_0.5Hz:
    rms_N: 51.2717
    peak_N: 76.0584
    design1_rms_N: 53.2644
    design1_peak_N: 83.6152
  load_const_40N_sine_90N_1Hz:
    rms_N: 52.8589
    peak_N: 80.1919
    design1_rms_N: 55.7788
    design1_peak_N: 87.2427
  load_const_-40N_sine_90N_1Hz:
    rms_N: 52.3407
    peak_N: 73.5784
    design1_rms_N: 55.0015
    design1_peak_N: 81.2554
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 53.0388
    peak_N: 77.8689
    design1_rms_N: 55.7612
    design1_peak_N: 84.3639
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 56.6582
    peak_N: 81.684
    design1_rms_N: 57.3606
    design1_peak_N: 83.9635
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 59.2572
    peak_N: 86.2284
    design1_rms_N: 59.9925
    design1_peak_N: 87.6106
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 60.5699
    peak_N: 76.4185
    design1_rms_N: 60.9271
    design1_peak_N: 78.5203
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 63.5329
    peak_N: 79.7762
    design1_rms_N: 63.8691
    design1_peak_N: 81.0034
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 55.2964
    peak_N: 84.8456
    design1_rms_N: 56.2239
    design1_peak_N: 87.4016
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 56.1292
    peak_N: 85.8887
    design1_rms_N: 57.2185
    design1_peak_N: 89.5568
wall_time_s: 167.6
code_commit: d3ee741b16860040cfa607cedc9fc9303a31ff72
