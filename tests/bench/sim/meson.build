# benchmarks of sim (suite 'bench'): one MPC step vs a dense condensed QP,
# one simulated step; JSON lines on stdout.
benchmark('sim_mpc', executable('bench_sim', 'bench_sim.c', '../../unit/sim/dense_qp.c',
    include_directories : include_directories('../../unit/sim'),
    dependencies : [gait_sim_dep, testutil_dep]),
  env : test_env, suite : ['bench', 'sim'], timeout : 120)
