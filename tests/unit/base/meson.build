test('base', executable('test_base', 'test_base.c',
    dependencies : [gaitcore_dep, testutil_dep, cmocka_dep]),
  env : test_env, suite : ['unit', 'base'], timeout : 30)
