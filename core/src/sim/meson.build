# sim: ballistic reference (ballistic.c), the structured MPC QP (mpc.c),
# the MPC-driven gait simulation on the nonlinear body model (sim.c).
# The Riccati kernels are plain loops over small matrices: at -O3 GCC
# vectorises them (about 1.3 x faster than -O2), so optimised builds get it.
gait_sim_c_args = get_option('optimization') in ['2', '3'] ? ['-O3'] : []
# Let the AVX2 + FMA clones of the hot kernels (mpc.c, sim.c) contract a * b + c
# into FMAs (ISO C mode turns contraction off); the portable clones have no
# FMA instruction, so nothing changes for them.
gait_sim_c_args += cc.get_supported_arguments('-ffp-contract=fast')
# The kernels' inner loops are mostly dot products: without reassociation GCC
# keeps them scalar. -fassociative-math (which needs -fno-signed-zeros and
# -fno-trapping-math) lets it vectorise the sums; NaN/Inf semantics are kept
# (no -ffinite-math-only: the solvers' isfinite() checks still hold).
if get_option('optimization') in ['2', '3']
  gait_sim_c_args += cc.get_supported_arguments('-fassociative-math', '-fno-signed-zeros', '-fno-trapping-math')
endif
# The vectors and matrix rows copied in the hot loops are a few dozen
# bytes: GCC's loop distribution turns such copy loops into libc memcpy /
# memmove calls, which cost more than the copies.
gait_sim_c_args += cc.get_supported_arguments('-fno-tree-loop-distribute-patterns')
gait_sim_lib = static_library('gait_sim',
  files('ballistic.c', 'mpc.c', 'sim.c'),
  include_directories : core_inc,
  c_args : gait_sim_c_args,
  dependencies : [gait_base_dep, gait_model_dep, lapacke_dep])
gait_sim_dep = declare_dependency(link_with : gait_sim_lib,
  include_directories : core_inc, dependencies : [gait_base_dep, gait_model_dep, lapacke_dep])
