# sim: ballistic reference (ballistic.c), the structured MPC QP (mpc.c),
# the MPC-driven gait simulation on the nonlinear body model (sim.c).
gait_sim_srcs = files('ballistic.c', 'mpc.c', 'sim.c')
gait_sim_lib = static_library('gait_sim', gait_sim_srcs,
  include_directories : core_inc,
  dependencies : [gait_base_dep, gait_model_dep, lapacke_dep])
gait_sim_dep = declare_dependency(link_with : gait_sim_lib,
  include_directories : core_inc, dependencies : [gait_base_dep, gait_model_dep, lapacke_dep])
