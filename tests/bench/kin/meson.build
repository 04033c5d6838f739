# benchmark of kin (suite bench): frames per second through the streaming
# pipeline for one stream of 14 joints; prints JSON lines.
benchmark('kin_stream', executable('bench_kin_stream', files('bench_kin_stream.c'),
    dependencies : [gait_kin_dep, kin_synth_dep, testutil_dep, m_dep]),
  env : test_env, suite : ['bench', 'kin'], timeout : 300)
