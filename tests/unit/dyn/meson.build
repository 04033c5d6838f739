# unit tests of dyn (suite unit, dyn): Newton-Euler against the body model
# (floating-base inverse and forward dynamics under known torques),
# criteria, centre-of-mass integration, comparison, bad input.
test('dyn_invdyn', executable('test_dyn_invdyn', files('test_invdyn.c'),
    dependencies : [gaitcore_dep, testutil_dep, cmocka_dep, m_dep]),
  suite : ['unit', 'dyn'], timeout : 30, env : test_env)
