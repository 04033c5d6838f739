# unit tests of daemon/ (gaitd_lib): configuration, gallery store, input
# validation, engine glue and worker pool. No DDS here (the daemon over DDS
# is tests/integration).
foreach t : ['config', 'store', 'validate', 'engine']
  test('daemon_' + t, executable('test_daemon_' + t, 'test_' + t + '.c',
      dependencies : [gaitd_dep, sqlite_dep, cmocka_dep, alloc_count_dep]),
    env : test_env, suite : ['unit', 'daemon'], timeout : 30)
endforeach
