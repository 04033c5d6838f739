# Benchmark of core/src/model (suite bench): mass matrix, bias, forward
# dynamics for 5/7/9 links in ns per call, next to MuJoCo's mj_forward on
# the same chain. Run with meson test --benchmark.
bench_model_args = mujoco_dep.found() ? ['-DGAIT_HAVE_MUJOCO=1'] : []
benchmark('model', executable('bench_model',
    files('bench_model.c', '../../unit/model/mjchain.c', '../../unit/model/model_testlib.c'),
    include_directories : include_directories('../../unit/model', '../../common'),
    c_args : bench_model_args,
    dependencies : [gait_model_dep, testutil_dep, m_dep, mujoco_dep]),
  env : test_env, suite : ['bench', 'model'], timeout : 120)
