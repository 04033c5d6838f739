# unit tests of daemon/ (gaitd_lib): configuration, gallery store, input
# validation, engine glue and worker pool. No DDS here (the daemon over DDS
# is tests/integration).
daemon_fixture = files('fixture.c')
# oom: every allocation of gaitd's request paths failed in turn (SQLite's
# and OpenCV's too), some thousands of runs
foreach t, timeout : { 'config' : 30, 'store' : 30, 'validate' : 30, 'engine' : 30, 'oom' : 180 }
  test('daemon_' + t, executable('test_daemon_' + t, 'test_' + t + '.c', daemon_fixture,
      dependencies : [gaitd_dep, sqlite_dep, cmocka_dep, alloc_count_dep, testutil_dep]),
    env : test_env, suite : ['unit', 'daemon'], timeout : timeout)
endforeach
# kinetics: a stream's body (height, mass, prosthesis) and its strides'
# StrideKinetics on the synthetic walker of the kinematics tests
test('daemon_kinetics', executable('test_daemon_kinetics', 'test_kinetics.c',
    dependencies : [gaitd_dep, kin_synth_dep, cmocka_dep]),
  env : test_env, suite : ['unit', 'daemon'], timeout : 30)
