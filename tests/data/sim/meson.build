# data tests of sim: `gait sim compare` on the real recordings (GAIT_DATA)
test('sim_compare', executable('test_sim_compare', 'test_sim_compare.c',
    dependencies : [testutil_dep]),
  depends : gait_exe, env : test_env, suite : ['data', 'sim'], timeout : 120)
