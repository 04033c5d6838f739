# unit tests of sim
test('sim_ballistic', executable('test_sim_ballistic', 'test_ballistic.c',
    dependencies : [gait_sim_dep, testutil_dep, cmocka_dep]),
  env : test_env, suite : ['unit', 'sim'], timeout : 30)
test('sim_mpc', executable('test_sim_mpc', 'test_mpc.c', 'dense_qp.c',
    dependencies : [gait_sim_dep, testutil_dep, alloc_count_dep, cmocka_dep]),
  env : test_env, suite : ['unit', 'sim'], timeout : 60)
test('sim_sim', executable('test_sim_sim', 'test_sim.c',
    dependencies : [gait_sim_dep, testutil_dep, alloc_count_dep, cmocka_dep]),
  env : test_env, suite : ['unit', 'sim'], timeout : 60)
test('sim_synth_cli', executable('test_sim_synth_cli', 'test_synth_cli.c',
    dependencies : [testutil_dep]),
  depends : gait_exe, env : test_env, suite : ['unit', 'sim'], timeout : 60)
