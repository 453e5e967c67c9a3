# Design 1 gains tuned for preset 'second_rig' by `pneumatic-force tune --preset second_rig --plants 2 --seed 31000000 --scenarios all`
# (procedure: evaluation/tuning.py, docs/benchmark.md). Read by the benchmark's design1_tuned.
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
  - 1991.36
  - 93.625
  kappa_rel: 0.5
  h_min: 1000.0
score:
  worst_ratio: 0.9797
  mean_rms_ratio: 0.823
paper_gains_score:
  worst_ratio: 1.0
  mean_rms_ratio: 1.0
design1_mean_rms_N: 3.5875
candidates_evaluated: 40
best_candidates:
- name: K1991.4_93.6_k0.5
  worst_ratio: 0.9797
  mean_rms_ratio: 0.823
- name: K1422.4_93.6_k0.5
  worst_ratio: 0.9818
  mean_rms_ratio: 0.839
- name: K995.7_93.6_k0.5
  worst_ratio: 0.9827
  mean_rms_ratio: 0.8591
- name: K2844.8_149.8_k0.5
  worst_ratio: 1.497
  mean_rms_ratio: 0.813
- name: K2844.8_74.9_k0.5
  worst_ratio: 1.0412
  mean_rms_ratio: 0.8223
- name: K1422.4_149.8_k0.5
  worst_ratio: 1.4673
  mean_rms_ratio: 0.8269
- name: K1991.4_74.9_k0.5
  worst_ratio: 1.0273
  mean_rms_ratio: 0.8386
- name: K711.2_149.8_k0.5
  worst_ratio: 1.4529
  mean_rms_ratio: 0.8423
winner_rows:
  sine_75N_1Hz:
    rms_N: 2.3238
    peak_N: 9.4248
    design1_rms_N: 2.7691
    design1_peak_N: 10.699
  sine_80N_1Hz:
    rms_N: 2.3474
    peak_N: 9.6303
    design1_rms_N: 2.8728
    design1_peak_N: 11.0692
  sine_85N_1Hz:
    rms_N: 2.3602
    peak_N: 9.646
    design1_rms_N: 2.9688
    design1_peak_N: 11.4468
  sine_90N_1Hz:
    rms_N: 2.3717
    peak_N: 9.6297
    design1_rms_N: 3.062
    design1_peak_N: 11.6773
  sine_95N_1Hz:
    rms_N: 2.3827
    peak_N: 9.6763
    design1_rms_N: 3.1521
    design1_peak_N: 11.8956
  sine_100N_1Hz:
    rms_N: 2.3933
    peak_N: 9.7107
    design1_rms_N: 3.2361
    design1_peak_N: 12.0648
  sine_90N_0.5Hz:
    rms_N: 2.3067
    peak_N: 9.5936
    design1_rms_N: 2.6466
    design1_peak_N: 10.3369
  sine_90N_1.5Hz:
    rms_N: 2.4816
    peak_N: 10.4003
    design1_rms_N: 3.2514
    design1_peak_N: 11.2037
  sine_90N_2Hz:
    rms_N: 2.5879
    peak_N: 10.3959
    design1_rms_N: 3.2771
    design1_peak_N: 11.6295
  sine_90N_2.5Hz:
    rms_N: 2.6536
    peak_N: 9.963
    design1_rms_N: 3.2139
    design1_peak_N: 11.0008
  sine_90N_3Hz:
    rms_N: 2.6904
    peak_N: 10.8534
    design1_rms_N: 3.1337
    design1_peak_N: 11.3843
  triangle_90N_1Hz:
    rms_N: 2.4009
    peak_N: 10.2544
    design1_rms_N: 2.9078
    design1_peak_N: 11.1319
  tooth_90N_1Hz:
    rms_N: 17.9544
    peak_N: 183.9478
    design1_rms_N: 18.3895
    design1_peak_N: 182.2926
  sine_90N_4Hz:
    rms_N: 2.6962
    peak_N: 11.9529
    design1_rms_N: 2.9602
    design1_peak_N: 11.1818
  sine_90N_5Hz:
    rms_N: 2.8015
    peak_N: 11.7707
    design1_rms_N: 2.8595
    design1_peak_N: 11.3788
  sine_20N_1Hz:
    rms_N: 2.2887
    peak_N: 9.4178
    design1_rms_N: 2.339
    design1_peak_N: 9.6028
  sine_50N_2Hz:
    rms_N: 2.4485
    peak_N: 9.7801
    design1_rms_N: 2.9585
    design1_peak_N: 11.1991
  sine_150N_1Hz:
    rms_N: 2.4257
    peak_N: 10.0443
    design1_rms_N: 3.5353
    design1_peak_N: 12.4154
  chirp_90N_0.5to5Hz:
    rms_N: 2.7073
    peak_N: 11.381
    design1_rms_N: 3.0595
    design1_peak_N: 11.5404
  step_up_60N_1.5s:
    rms_N: 4.7729
    peak_N: 64.9193
    design1_rms_N: 5.0344
    design1_peak_N: 64.9193
  step_down_60N_1.5s:
    rms_N: 4.7453
    peak_N: 64.2695
    design1_rms_N: 5.0145
    design1_peak_N: 64.4166
  random_80N_3Hz:
    rms_N: 2.3372
    peak_N: 9.4447
    design1_rms_N: 2.551
    design1_peak_N: 9.6571
  random_120N_5Hz:
    rms_N: 2.4732
    peak_N: 10.1273
    design1_rms_N: 2.8933
    design1_peak_N: 11.4899
  stop_right_sine_40N_off60N_1Hz:
    rms_N: 2.3374
    peak_N: 9.8384
    design1_rms_N: 2.7555
    design1_peak_N: 11.1445
  stop_left_sine_40N_off-60N_1Hz:
    rms_N: 2.3267
    peak_N: 9.5441
    design1_rms_N: 2.6908
    design1_peak_N: 10.9496
  stop_right_sine_90N_off30N_2Hz:
    rms_N: 2.8885
    peak_N: 15.8087
    design1_rms_N: 3.8678
    design1_peak_N: 14.1143
  start_left_sine_90N_1Hz:
    rms_N: 2.4729
    peak_N: 9.9893
    design1_rms_N: 3.7296
    design1_peak_N: 12.8053
  start_right_sine_90N_0.5Hz:
    rms_N: 2.3451
    peak_N: 9.5445
    design1_rms_N: 3.032
    design1_peak_N: 11.0837
  load_const_40N_sine_90N_1Hz:
    rms_N: 2.5032
    peak_N: 15.439
    design1_rms_N: 3.4456
    design1_peak_N: 14.9432
  load_const_-40N_sine_90N_1Hz:
    rms_N: 2.5277
    peak_N: 13.7229
    design1_rms_N: 3.7875
    design1_peak_N: 14.5469
  load_sine_30N_2Hz_sine_90N_1Hz:
    rms_N: 2.3991
    peak_N: 10.1902
    design1_rms_N: 3.1641
    design1_peak_N: 11.4586
  spring_2kNpm_sine_90N_1Hz:
    rms_N: 2.3771
    peak_N: 9.6963
    design1_rms_N: 3.1215
    design1_peak_N: 11.4689
  spring_10kNpm_sine_90N_2Hz:
    rms_N: 2.5864
    peak_N: 10.3832
    design1_rms_N: 3.2284
    design1_peak_N: 11.3722
  contact_20kNpm_sine_40N_off60N_1Hz:
    rms_N: 2.2978
    peak_N: 9.3964
    design1_rms_N: 2.4806
    design1_peak_N: 10.1641
  contact_200kNpm_sine_40N_off60N_2Hz:
    rms_N: 2.407
    peak_N: 9.6264
    design1_rms_N: 2.8164
    design1_peak_N: 10.9995
  motion_50mm_0.5Hz_sine_90N_1Hz:
    rms_N: 2.3324
    peak_N: 9.635
    design1_rms_N: 3.0644
    design1_peak_N: 11.7982
  motion_20mm_2Hz_sine_90N_1Hz:
    rms_N: 2.541
    peak_N: 9.9022
    design1_rms_N: 3.467
    design1_peak_N: 13.0202
wall_time_s: 299.2
code_commit: 755aad79687c02e3cf588501e9ddffe5e08ca6b9
