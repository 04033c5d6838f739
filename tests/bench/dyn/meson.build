# benchmark of dyn (suite bench): one stride's inverse dynamics with the
# ground reaction estimated (the signature's energy group); JSON lines.
benchmark('dyn_stride', executable('bench_dyn_stride', files('bench_dyn_stride.c'),
    dependencies : [gaitcore_dep, kin_synth_dep, testutil_dep, m_dep]),
  env : test_env, suite : ['bench', 'dyn'], timeout : 120)
