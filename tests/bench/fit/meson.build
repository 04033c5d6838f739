# benchmarks of fit (suite 'bench'): one stride fitted, CPU ms, simulated
# steps per fit; JSON lines on stdout. Target: < 500 ms per stride.
benchmark('fit_stride', executable('bench_fit', 'bench_fit.c',
    dependencies : [gait_fit_dep, gait_kin_dep, gait_io_dep, fit_synth_dep, testutil_dep]),
  env : test_env, suite : ['bench', 'fit'], timeout : 120)
