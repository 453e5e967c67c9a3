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
  - 3982.72
  - 74.9
  kappa_rel: 0.5
  h_min: 1000.0
score:
  worst_ratio: 0.9812
  mean_rms_ratio: 0.699
paper_gains_score:
  worst_ratio: 0.983
  mean_rms_ratio: 0.7231
design1_mean_rms_N: 9.4799
candidates_evaluated: 40
best_candidates:
- name: K3982.7_74.9_k0.5
  worst_ratio: 0.9812
  mean_rms_ratio: 0.699
- name: K2844.8_74.9_k0.5
  worst_ratio: 0.9822
  mean_rms_ratio: 0.6998
- name: K1991.4_74.9_k0.5
  worst_ratio: 0.9835
  mean_rms_ratio: 0.7018
- name: K2844.8_74.9_k0.25
  worst_ratio: 0.9864
  mean_rms_ratio: 0.7034
- name: K1422.4_74.9_k0.5
  worst_ratio: 0.984
  mean_rms_ratio: 0.7045
- name: K3982.7_59.9_k0.5
  worst_ratio: 0.9895
  mean_rms_ratio: 0.7047
- name: K2844.8_59.9_k0.5
  worst_ratio: 0.992
  mean_rms_ratio: 0.7058
- name: K1991.4_59.9_k0.5
  worst_ratio: 0.9939
  mean_rms_ratio: 0.7081
winner_rows:
  sine_75N_1Hz:
    rms_N: 5.3014
    peak_N: 16.6147
    design1_rms_N: 8.9751
    design1_peak_N: 23.0665
  sine_80N_1Hz:
    rms_N: 5.7804
    peak_N: 17.454
    design1_rms_N: 8.2663
    design1_peak_N: 21.2353
  sine_85N_1Hz:
    rms_N: 6.2847
    peak_N: 18.7466
    design1_rms_N: 8.6265
    design1_peak_N: 22.1332
  sine_90N_1Hz:
    rms_N: 6.775
    peak_N: 19.7161
    design1_rms_N: 9.0034
    design1_peak_N: 22.9219
  sine_95N_1Hz:
    rms_N: 7.2851
    peak_N: 20.8819
    design1_rms_N: 9.396
    design1_peak_N: 23.7071
  sine_100N_1Hz:
    rms_N: 7.8021
    peak_N: 21.593
    design1_rms_N: 9.8199
    design1_peak_N: 24.6508
  sine_90N_0.5Hz:
    rms_N: 4.2712
    peak_N: 12.7482
    design1_rms_N: 7.2063
    design1_peak_N: 18.0737
  sine_90N_1.5Hz:
    rms_N: 8.07
    peak_N: 23.2697
    design1_rms_N: 10.1301
    design1_peak_N: 24.3155
  sine_90N_2Hz:
    rms_N: 8.7614
    peak_N: 20.9505
    design1_rms_N: 10.6489
    design1_peak_N: 23.5501
  sine_90N_2.5Hz:
    rms_N: 9.4713
    peak_N: 21.2234
    design1_rms_N: 10.9433
    design1_peak_N: 22.795
  sine_90N_3Hz:
    rms_N: 10.0301
    peak_N: 20.6945
    design1_rms_N: 11.305
    design1_peak_N: 22.1636
  triangle_90N_1Hz:
    rms_N: 5.0209
    peak_N: 18.0537
    design1_rms_N: 7.7257
    design1_peak_N: 22.0049
  tooth_90N_1Hz:
    rms_N: 22.8606
    peak_N: 181.6893
    design1_rms_N: 23.2996
    design1_peak_N: 179.1113
  sine_90N_4Hz:
    rms_N: 10.9192
    peak_N: 21.5739
    design1_rms_N: 11.8991
    design1_peak_N: 23.282
  sine_90N_5Hz:
    rms_N: 12.155
    peak_N: 23.6709
    design1_rms_N: 12.7563
    design1_peak_N: 24.9491
  sine_20N_1Hz:
    rms_N: 1.0345
    peak_N: 4.3691
    design1_rms_N: 3.1812
    design1_peak_N: 9.0579
  sine_50N_2Hz:
    rms_N: 4.3251
    peak_N: 14.1846
    design1_rms_N: 6.6546
    design1_peak_N: 15.603
  sine_150N_1Hz:
    rms_N: 13.7502
    peak_N: 33.0844
    design1_rms_N: 15.2446
    design1_peak_N: 35.1789
  chirp_90N_0.5to5Hz:
    rms_N: 10.2944
    peak_N: 21.6028
    design1_rms_N: 11.7168
    design1_peak_N: 25.6208
  step_up_60N_1.5s:
    rms_N: 4.5975
    peak_N: 61.8453
    design1_rms_N: 5.5619
    design1_peak_N: 62.2339
  step_down_60N_1.5s:
    rms_N: 4.4956
    peak_N: 61.5863
    design1_rms_N: 5.9113
    design1_peak_N: 61.8428
  random_80N_3Hz:
    rms_N: 1.654
    peak_N: 6.833
    design1_rms_N: 3.9564
    design1_peak_N: 9.919
  random_120N_5Hz:
    rms_N: 4.8122
    peak_N: 16.7636
    design1_rms_N: 7.6036
    design1_peak_N: 22.7687
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 1.1547
    peak_N: 7.1926
    design1_rms_N: 6.4539
    design1_peak_N: 21.4174
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 3.9146
    peak_N: 13.5937
    design1_rms_N: 5.3413
    design1_peak_N: 14.4608
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 6.1822
    peak_N: 28.1214
    design1_rms_N: 11.3746
    design1_peak_N: 30.4997
  start_left_sine_90N_1Hz:
    rms_N: 4.7748
    peak_N: 13.556
    design1_rms_N: 9.7223
    design1_peak_N: 22.0227
  start_right_sine_90N_0.5Hz:
    rms_N: 4.5971
    peak_N: 12.5765
    design1_rms_N: 7.3058
    design1_peak_N: 18.4819
  load_const_40N_sine_90N_1Hz:
    rms_N: 6.9887
    peak_N: 19.8185
    design1_rms_N: 9.684
    design1_peak_N: 25.6861
  load_const_-40N_sine_90N_1Hz:
    rms_N: 2.6087
    peak_N: 17.0421
    design1_rms_N: 12.7645
    design1_peak_N: 37.8168
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 6.3497
    peak_N: 15.1098
    design1_rms_N: 9.2419
    design1_peak_N: 19.4427
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 7.5941
    peak_N: 20.4914
    design1_rms_N: 9.6923
    design1_peak_N: 22.3452
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 9.0485
    peak_N: 19.4997
    design1_rms_N: 10.5755
    design1_peak_N: 21.6371
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 2.3488
    peak_N: 8.6716
    design1_rms_N: 5.2599
    design1_peak_N: 13.4297
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 3.6944
    peak_N: 12.8056
    design1_rms_N: 5.5454
    design1_peak_N: 12.764
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 14.2618
    peak_N: 36.5427
    design1_rms_N: 16.9264
    design1_peak_N: 41.3478
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 9.687
    peak_N: 29.5031
    design1_rms_N: 11.0379
    design1_peak_N: 31.2572
wall_time_s: 192.6
code_commit: a09afddd35319f612d304fd2350ad1300fd8c352
