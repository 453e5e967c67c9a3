# Design 1 gains tuned for preset 'wide_full' by `pneumatic-force tune --preset wide_full --plants 6 --seed 31000000 --scenarios all`
# (procedure: evaluation/tuning.py, docs/benchmark.md). Read by the benchmark's design1_tuned.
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
  - 3982.72
  - 74.9
  kappa_rel: 0.5
  h_min: 1000.0
score:
  worst_ratio: 1.0026
  mean_rms_ratio: 0.8414
paper_gains_score:
  worst_ratio: 1.0
  mean_rms_ratio: 1.0
design1_mean_rms_N: 9.4799
candidates_evaluated: 40
best_candidates:
- name: K3982.7_74.9_k0.5
  worst_ratio: 1.0026
  mean_rms_ratio: 0.8414
- name: K2844.8_74.9_k0.5
  worst_ratio: 1.0011
  mean_rms_ratio: 0.8658
- name: K177.8_74.9_k0.5
  worst_ratio: 1.0
  mean_rms_ratio: 1.0
- name: K3982.7_93.6_k0.5
  worst_ratio: 1.0462
  mean_rms_ratio: 0.8314
- name: K2844.8_149.8_k0.5
  worst_ratio: 1.1651
  mean_rms_ratio: 0.8501
- name: K2844.8_93.6_k0.5
  worst_ratio: 1.0414
  mean_rms_ratio: 0.8512
- name: K3982.7_59.9_k0.5
  worst_ratio: 1.039
  mean_rms_ratio: 0.8588
- name: K2844.8_74.9_k1
  worst_ratio: 1.1527
  mean_rms_ratio: 0.8725
winner_rows:
  sine_75N_1Hz:
    rms_N: 6.1981
    peak_N: 18.0272
    design1_rms_N: 8.9751
    design1_peak_N: 23.0665
  sine_80N_1Hz:
    rms_N: 6.6331
    peak_N: 18.603
    design1_rms_N: 8.2663
    design1_peak_N: 21.2353
  sine_85N_1Hz:
    rms_N: 7.0856
    peak_N: 19.9893
    design1_rms_N: 8.6265
    design1_peak_N: 22.1332
  sine_90N_1Hz:
    rms_N: 7.5359
    peak_N: 20.8804
    design1_rms_N: 9.0034
    design1_peak_N: 22.9219
  sine_95N_1Hz:
    rms_N: 8.0278
    peak_N: 22.3392
    design1_rms_N: 9.396
    design1_peak_N: 23.7071
  sine_100N_1Hz:
    rms_N: 8.5695
    peak_N: 24.1889
    design1_rms_N: 9.8199
    design1_peak_N: 24.6508
  sine_90N_0.5Hz:
    rms_N: 4.9668
    peak_N: 13.5876
    design1_rms_N: 7.2063
    design1_peak_N: 18.0737
  sine_90N_1.5Hz:
    rms_N: 8.9334
    peak_N: 23.8491
    design1_rms_N: 10.1301
    design1_peak_N: 24.3155
  sine_90N_2Hz:
    rms_N: 9.6403
    peak_N: 21.8473
    design1_rms_N: 10.6489
    design1_peak_N: 23.5501
  sine_90N_2.5Hz:
    rms_N: 10.255
    peak_N: 22.2805
    design1_rms_N: 10.9433
    design1_peak_N: 22.795
  sine_90N_3Hz:
    rms_N: 10.7076
    peak_N: 22.0327
    design1_rms_N: 11.305
    design1_peak_N: 22.1636
  triangle_90N_1Hz:
    rms_N: 5.9977
    peak_N: 20.0667
    design1_rms_N: 7.7257
    design1_peak_N: 22.0049
  tooth_90N_1Hz:
    rms_N: 23.011
    peak_N: 181.105
    design1_rms_N: 23.2996
    design1_peak_N: 179.1113
  sine_90N_4Hz:
    rms_N: 11.5892
    peak_N: 24.1808
    design1_rms_N: 11.8991
    design1_peak_N: 23.282
  sine_90N_5Hz:
    rms_N: 12.7899
    peak_N: 26.1634
    design1_rms_N: 12.7563
    design1_peak_N: 24.9491
  sine_20N_1Hz:
    rms_N: 1.7286
    peak_N: 6.4819
    design1_rms_N: 3.1812
    design1_peak_N: 9.0579
  sine_50N_2Hz:
    rms_N: 5.7416
    peak_N: 14.6073
    design1_rms_N: 6.6546
    design1_peak_N: 15.603
  sine_150N_1Hz:
    rms_N: 14.3898
    peak_N: 35.4984
    design1_rms_N: 15.2446
    design1_peak_N: 35.1789
  chirp_90N_0.5to5Hz:
    rms_N: 11.2743
    peak_N: 25.8806
    design1_rms_N: 11.7168
    design1_peak_N: 25.6208
  step_up_60N_1.5s:
    rms_N: 5.3266
    peak_N: 61.7905
    design1_rms_N: 5.5619
    design1_peak_N: 62.2339
  step_down_60N_1.5s:
    rms_N: 5.3258
    peak_N: 61.6784
    design1_rms_N: 5.9113
    design1_peak_N: 61.8428
  random_80N_3Hz:
    rms_N: 3.2073
    peak_N: 9.2339
    design1_rms_N: 3.9564
    design1_peak_N: 9.919
  random_120N_5Hz:
    rms_N: 6.944
    peak_N: 19.1916
    design1_rms_N: 7.6036
    design1_peak_N: 22.7687
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 4.0014
    peak_N: 18.2712
    design1_rms_N: 6.4539
    design1_peak_N: 21.4174
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 4.4064
    peak_N: 14.1304
    design1_rms_N: 5.3413
    design1_peak_N: 14.4608
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 9.9682
    peak_N: 32.8988
    design1_rms_N: 11.3746
    design1_peak_N: 30.4997
  start_left_sine_90N_1Hz:
    rms_N: 6.3589
    peak_N: 17.1836
    design1_rms_N: 9.7223
    design1_peak_N: 22.0227
  start_right_sine_90N_0.5Hz:
    rms_N: 5.354
    peak_N: 14.5178
    design1_rms_N: 7.3058
    design1_peak_N: 18.4819
  load_const_40N_sine_90N_1Hz:
    rms_N: 8.0643
    peak_N: 23.2082
    design1_rms_N: 9.684
    design1_peak_N: 25.6861
  load_const_-40N_sine_90N_1Hz:
    rms_N: 8.2075
    peak_N: 31.1387
    design1_rms_N: 12.7645
    design1_peak_N: 37.8168
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 7.0148
    peak_N: 15.5606
    design1_rms_N: 9.2419
    design1_peak_N: 19.4427
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 8.6029
    peak_N: 22.2892
    design1_rms_N: 9.6923
    design1_peak_N: 22.3452
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 10.2119
    peak_N: 20.4246
    design1_rms_N: 10.5755
    design1_peak_N: 21.6371
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 3.3314
    peak_N: 10.1579
    design1_rms_N: 5.2599
    design1_peak_N: 13.4297
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 5.0773
    peak_N: 12.9462
    design1_rms_N: 5.5454
    design1_peak_N: 12.764
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 16.2598
    peak_N: 40.1503
    design1_rms_N: 16.9264
    design1_peak_N: 41.3478
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 10.491
    peak_N: 30.7973
    design1_rms_N: 11.0379
    design1_peak_N: 31.2572
wall_time_s: 1287.9
code_commit: c4bbd4401e8a197a0621c30bcc4ee194dfb96eaa
