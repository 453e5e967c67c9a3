# Design 1 gains tuned for preset 'second_rig' by `pneumatic-force tune --preset second_rig --plants 2 --seed 31000000 --scenarios all --adaptive`
# (procedure: evaluation/tuning.py, docs/benchmark.md). Read by the benchmark's design1_adaptive.
format: pneumatic-force design1_tuned gains
preset: second_rig
preset_sha256: ce117149fda22738ef343c1acfec4c93d81ce1f95c7f3a810f14573ed0a23816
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
procedure: 'evaluation/tuning.py (docs/benchmark.md, design1_tuned): two-stage grid, worst-row criterion with tolerance
  0.02, mean rms ratio as tie-break'
gains:
  K:
  - 1422.4
  - 74.9
  kappa_rel: 0.25
  h_min: 1000.0
score:
  worst_ratio: 0.9773
  mean_rms_ratio: 0.7743
paper_gains_score:
  worst_ratio: 0.9776
  mean_rms_ratio: 0.7792
design1_mean_rms_N: 3.5875
candidates_evaluated: 40
best_candidates:
- name: K1422.4_74.9_k0.25
  worst_ratio: 0.9773
  mean_rms_ratio: 0.7743
- name: K995.7_74.9_k0.5
  worst_ratio: 0.9893
  mean_rms_ratio: 0.7777
- name: K1422.4_74.9_k0.5
  worst_ratio: 0.9969
  mean_rms_ratio: 0.7777
- name: K711.2_74.9_k0.5
  worst_ratio: 0.9841
  mean_rms_ratio: 0.7779
- name: K355.6_74.9_k0.5
  worst_ratio: 0.9775
  mean_rms_ratio: 0.7786
- name: K177.8_74.9_k0.5
  worst_ratio: 0.9776
  mean_rms_ratio: 0.7792
- name: K1422.4_59.9_k0.5
  worst_ratio: 0.9948
  mean_rms_ratio: 0.7804
- name: K995.7_59.9_k0.5
  worst_ratio: 0.9924
  mean_rms_ratio: 0.7805
winner_rows:
  sine_75N_1Hz:
    rms_N: 2.2873
    peak_N: 9.4675
    design1_rms_N: 2.7691
    design1_peak_N: 10.699
  sine_80N_1Hz:
    rms_N: 2.2907
    peak_N: 9.6303
    design1_rms_N: 2.8728
    design1_peak_N: 11.0692
  sine_85N_1Hz:
    rms_N: 2.2912
    peak_N: 9.5356
    design1_rms_N: 2.9688
    design1_peak_N: 11.4468
  sine_90N_1Hz:
    rms_N: 2.2914
    peak_N: 9.49
    design1_rms_N: 3.062
    design1_peak_N: 11.6773
  sine_95N_1Hz:
    rms_N: 2.2916
    peak_N: 9.4811
    design1_rms_N: 3.1521
    design1_peak_N: 11.8956
  sine_100N_1Hz:
    rms_N: 2.2921
    peak_N: 9.4722
    design1_rms_N: 3.2361
    design1_peak_N: 12.0648
  sine_90N_0.5Hz:
    rms_N: 2.2881
    peak_N: 9.4832
    design1_rms_N: 2.6466
    design1_peak_N: 10.3369
  sine_90N_1.5Hz:
    rms_N: 2.2976
    peak_N: 9.2867
    design1_rms_N: 3.2514
    design1_peak_N: 11.2037
  sine_90N_2Hz:
    rms_N: 2.3047
    peak_N: 9.5372
    design1_rms_N: 3.2771
    design1_peak_N: 11.6295
  sine_90N_2.5Hz:
    rms_N: 2.3135
    peak_N: 9.5103
    design1_rms_N: 3.2139
    design1_peak_N: 11.0008
  sine_90N_3Hz:
    rms_N: 2.3306
    peak_N: 9.9074
    design1_rms_N: 3.1337
    design1_peak_N: 11.3843
  triangle_90N_1Hz:
    rms_N: 2.3006
    peak_N: 9.5735
    design1_rms_N: 2.9078
    design1_peak_N: 11.1319
  tooth_90N_1Hz:
    rms_N: 17.8266
    peak_N: 184.5364
    design1_rms_N: 18.3895
    design1_peak_N: 182.2926
  sine_90N_4Hz:
    rms_N: 2.3907
    peak_N: 10.126
    design1_rms_N: 2.9602
    design1_peak_N: 11.1818
  sine_90N_5Hz:
    rms_N: 2.5052
    peak_N: 10.2983
    design1_rms_N: 2.8595
    design1_peak_N: 11.3788
  sine_20N_1Hz:
    rms_N: 2.2859
    peak_N: 9.4668
    design1_rms_N: 2.339
    design1_peak_N: 9.6028
  sine_50N_2Hz:
    rms_N: 2.2907
    peak_N: 9.4381
    design1_rms_N: 2.9585
    design1_peak_N: 11.1991
  sine_150N_1Hz:
    rms_N: 2.2995
    peak_N: 9.3541
    design1_rms_N: 3.5353
    design1_peak_N: 12.4154
  chirp_90N_0.5to5Hz:
    rms_N: 2.3722
    peak_N: 9.9427
    design1_rms_N: 3.0595
    design1_peak_N: 11.5404
  step_up_60N_1.5s:
    rms_N: 4.1797
    peak_N: 64.9438
    design1_rms_N: 5.0344
    design1_peak_N: 64.9193
  step_down_60N_1.5s:
    rms_N: 4.1364
    peak_N: 64.1591
    design1_rms_N: 5.0145
    design1_peak_N: 64.4166
  random_80N_3Hz:
    rms_N: 2.2875
    peak_N: 9.5562
    design1_rms_N: 2.551
    design1_peak_N: 9.6571
  random_120N_5Hz:
    rms_N: 2.2979
    peak_N: 9.465
    design1_rms_N: 2.8933
    design1_peak_N: 11.4899
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 2.2949
    peak_N: 9.4996
    design1_rms_N: 2.7555
    design1_peak_N: 11.1445
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 2.2939
    peak_N: 9.498
    design1_rms_N: 2.6908
    design1_peak_N: 10.9496
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 2.4384
    peak_N: 13.6499
    design1_rms_N: 3.8678
    design1_peak_N: 14.1143
  start_left_sine_90N_1Hz:
    rms_N: 2.311
    peak_N: 9.402
    design1_rms_N: 3.7296
    design1_peak_N: 12.8053
  start_right_sine_90N_0.5Hz:
    rms_N: 2.2954
    peak_N: 9.4464
    design1_rms_N: 3.032
    design1_peak_N: 11.0837
  load_const_40N_sine_90N_1Hz:
    rms_N: 2.4164
    peak_N: 13.9946
    design1_rms_N: 3.4456
    design1_peak_N: 14.9432
  load_const_-40N_sine_90N_1Hz:
    rms_N: 2.4088
    peak_N: 13.7524
    design1_rms_N: 3.7875
    design1_peak_N: 14.5469
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 2.2972
    peak_N: 9.5194
    design1_rms_N: 3.1641
    design1_peak_N: 11.4586
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 2.2911
    peak_N: 9.3796
    design1_rms_N: 3.1215
    design1_peak_N: 11.4689
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 2.3066
    peak_N: 9.4916
    design1_rms_N: 3.2284
    design1_peak_N: 11.3722
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 2.2932
    peak_N: 9.4751
    design1_rms_N: 2.4806
    design1_peak_N: 10.1641
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 2.3189
    peak_N: 9.8735
    design1_rms_N: 2.8164
    design1_peak_N: 10.9995
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 2.2879
    peak_N: 9.4777
    design1_rms_N: 3.0644
    design1_peak_N: 11.7982
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 2.3063
    peak_N: 9.3796
    design1_rms_N: 3.467
    design1_peak_N: 13.0202
wall_time_s: 51.1
code_commit: fcda8934183d83b5d6afa46a3d23a09aedf73aa1
