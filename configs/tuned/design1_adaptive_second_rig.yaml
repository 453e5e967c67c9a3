# Design 1 gains tuned for preset 'second_rig' by `pneumatic-force tune --preset second_rig --plants 2 --seed 31000000 --scenarios all --adaptive`
# (procedure: baselines/tuning.py, docs/benchmark.md). Read by the benchmark's design1_adaptive.
format: pneumatic-force design1_tuned gains
preset: second_rig
command:
- pneumatic-force
- tune
- --preset
- second_rig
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
nominal: 'second_rig.yaml: its nominal block: alpha_n 1.1999, beta_n 0.85, S_l 0.000804 m^2, S_r 0.000804 m^2, L
  0.4 m, P_s 501 kPa, V_d 2.5e-05/2.5e-05 m^3, W 0.01 m, u_max 0.002 m'
procedure: 'baselines/tuning.py (docs/benchmark.md, design1_tuned): two-stage grid, worst-row criterion with tolerance
  0.02, mean rms ratio as tie-break'
gains:
  K:
  - 711.2
  - 74.9
  kappa_rel: 0.25
  h_min: 1000.0
score:
  worst_ratio: 0.9771
  mean_rms_ratio: 0.7738
paper_gains_score:
  worst_ratio: 1.0038
  mean_rms_ratio: 0.7788
design1_mean_rms_N: 3.5875
candidates_evaluated: 40
best_candidates:
- name: K711.2_74.9_k0.25
  worst_ratio: 0.9771
  mean_rms_ratio: 0.7738
- name: K995.7_59.9_k0.5
  worst_ratio: 0.9768
  mean_rms_ratio: 0.7778
- name: K711.2_59.9_k0.5
  worst_ratio: 0.9767
  mean_rms_ratio: 0.7785
- name: K497.8_59.9_k0.5
  worst_ratio: 0.9767
  mean_rms_ratio: 0.7794
- name: K1422.4_74.9_k0.5
  worst_ratio: 1.0358
  mean_rms_ratio: 0.7766
- name: K995.7_74.9_k0.5
  worst_ratio: 1.0259
  mean_rms_ratio: 0.7768
- name: K711.2_74.9_k0.5
  worst_ratio: 1.0187
  mean_rms_ratio: 0.7772
- name: K2844.8_74.9_k0.5
  worst_ratio: 1.0658
  mean_rms_ratio: 0.7775
winner_rows:
  sine_75N_1Hz:
    rms_N: 2.2871
    peak_N: 9.4552
    design1_rms_N: 2.7691
    design1_peak_N: 10.699
  sine_80N_1Hz:
    rms_N: 2.2906
    peak_N: 9.6425
    design1_rms_N: 2.8728
    design1_peak_N: 11.0692
  sine_85N_1Hz:
    rms_N: 2.2916
    peak_N: 9.5724
    design1_rms_N: 2.9688
    design1_peak_N: 11.4468
  sine_90N_1Hz:
    rms_N: 2.292
    peak_N: 9.5513
    design1_rms_N: 3.062
    design1_peak_N: 11.6773
  sine_95N_1Hz:
    rms_N: 2.2924
    peak_N: 9.5301
    design1_rms_N: 3.1521
    design1_peak_N: 11.8956
  sine_100N_1Hz:
    rms_N: 2.2933
    peak_N: 9.5213
    design1_rms_N: 3.2361
    design1_peak_N: 12.0648
  sine_90N_0.5Hz:
    rms_N: 2.2881
    peak_N: 9.4955
    design1_rms_N: 2.6466
    design1_peak_N: 10.3369
  sine_90N_1.5Hz:
    rms_N: 2.2986
    peak_N: 9.2622
    design1_rms_N: 3.2514
    design1_peak_N: 11.2037
  sine_90N_2Hz:
    rms_N: 2.3072
    peak_N: 9.4882
    design1_rms_N: 3.2771
    design1_peak_N: 11.6295
  sine_90N_2.5Hz:
    rms_N: 2.3203
    peak_N: 9.5123
    design1_rms_N: 3.2139
    design1_peak_N: 11.0008
  sine_90N_3Hz:
    rms_N: 2.3413
    peak_N: 9.9723
    design1_rms_N: 3.1337
    design1_peak_N: 11.3843
  triangle_90N_1Hz:
    rms_N: 2.2995
    peak_N: 9.5858
    design1_rms_N: 2.9078
    design1_peak_N: 11.1319
  tooth_90N_1Hz:
    rms_N: 17.5876
    peak_N: 184.5854
    design1_rms_N: 18.3895
    design1_peak_N: 182.2926
  sine_90N_4Hz:
    rms_N: 2.4086
    peak_N: 10.2364
    design1_rms_N: 2.9602
    design1_peak_N: 11.1818
  sine_90N_5Hz:
    rms_N: 2.5257
    peak_N: 10.2493
    design1_rms_N: 2.8595
    design1_peak_N: 11.3788
  sine_20N_1Hz:
    rms_N: 2.2855
    peak_N: 9.4668
    design1_rms_N: 2.339
    design1_peak_N: 9.6028
  sine_50N_2Hz:
    rms_N: 2.2934
    peak_N: 9.3768
    design1_rms_N: 2.9585
    design1_peak_N: 11.1991
  sine_150N_1Hz:
    rms_N: 2.3018
    peak_N: 9.3958
    design1_rms_N: 3.5353
    design1_peak_N: 12.4154
  chirp_90N_0.5to5Hz:
    rms_N: 2.3844
    peak_N: 10.0285
    design1_rms_N: 3.0595
    design1_peak_N: 11.5404
  step_up_60N_1.5s:
    rms_N: 3.9242
    peak_N: 64.9439
    design1_rms_N: 5.0344
    design1_peak_N: 64.9193
  step_down_60N_1.5s:
    rms_N: 3.8743
    peak_N: 64.1469
    design1_rms_N: 5.0145
    design1_peak_N: 64.4166
  random_80N_3Hz:
    rms_N: 2.2888
    peak_N: 9.593
    design1_rms_N: 2.551
    design1_peak_N: 9.6571
  random_120N_5Hz:
    rms_N: 2.3102
    peak_N: 9.5651
    design1_rms_N: 2.8933
    design1_peak_N: 11.4899
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 2.3085
    peak_N: 9.6223
    design1_rms_N: 2.7555
    design1_peak_N: 11.1445
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 2.3097
    peak_N: 9.5348
    design1_rms_N: 2.6908
    design1_peak_N: 10.9496
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 2.4694
    peak_N: 14.5151
    design1_rms_N: 3.8678
    design1_peak_N: 14.1143
  start_left_sine_90N_1Hz:
    rms_N: 2.3253
    peak_N: 9.5614
    design1_rms_N: 3.7296
    design1_peak_N: 12.8053
  start_right_sine_90N_0.5Hz:
    rms_N: 2.2992
    peak_N: 9.4464
    design1_rms_N: 3.032
    design1_peak_N: 11.0837
  load_const_40N_sine_90N_1Hz:
    rms_N: 2.4215
    peak_N: 14.3011
    design1_rms_N: 3.4456
    design1_peak_N: 14.9432
  load_const_-40N_sine_90N_1Hz:
    rms_N: 2.4265
    peak_N: 13.9738
    design1_rms_N: 3.7875
    design1_peak_N: 14.5469
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 2.2995
    peak_N: 9.5562
    design1_rms_N: 3.1641
    design1_peak_N: 11.4586
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 2.2917
    peak_N: 9.4041
    design1_rms_N: 3.1215
    design1_peak_N: 11.4689
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 2.3141
    peak_N: 9.4423
    design1_rms_N: 3.2284
    design1_peak_N: 11.3722
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 2.3121
    peak_N: 9.5609
    design1_rms_N: 2.4806
    design1_peak_N: 10.1641
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 2.3767
    peak_N: 10.2536
    design1_rms_N: 2.8164
    design1_peak_N: 10.9995
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 2.2884
    peak_N: 9.4777
    design1_rms_N: 3.0644
    design1_peak_N: 11.7982
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 2.3225
    peak_N: 9.3644
    design1_rms_N: 3.467
    design1_peak_N: 13.0202
wall_time_s: 70.7
code_commit: a09afddd35319f612d304fd2350ad1300fd8c352
