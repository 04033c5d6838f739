# bench tests of id: the brute-force matcher against memory bandwidth and
# OpenCV's BFMatcher / FLANN (meson test --benchmark --suite id).
benchmark('id_match', executable('bench_id_match', 'bench_match.c',
    dependencies : [gaitcore_dep, testutil_dep],
    c_args : ['-O3']),
  env : test_env, suite : ['bench', 'id'], timeout : 120)
