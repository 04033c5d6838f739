# unit tests of dyn (suite unit, dyn): Newton-Euler against the body model
# (floating-base inverse and forward dynamics under known torques), on a
# step of the simulator, criteria, centre-of-mass integration, comparison,
# bad input. exact.c: exact segment kinematics of a model state.
dyn_exact = files('exact.c')
test('dyn_invdyn', executable('test_dyn_invdyn', files('test_invdyn.c') + dyn_exact,
    dependencies : [gaitcore_dep, testutil_dep, alloc_count_dep, cmocka_dep, m_dep]),
  suite : ['unit', 'dyn'], timeout : 30, env : test_env)
test('dyn_sim_stride', executable('test_dyn_sim_stride', files('test_sim_stride.c') + dyn_exact,
    dependencies : [gaitcore_dep, testutil_dep, cmocka_dep, m_dep]),
  suite : ['unit', 'dyn'], timeout : 30, env : test_env)
