# fit/: subject-specific 7-link parameters by MPC-driven simulation of a
# stride and Levenberg-Marquardt (gait/fit.h).
gait_fit_lib = static_library('gait_fit',
  files('fit.c', 'fit_walk.c'),
  include_directories : core_inc,
  c_args : core_c_args,
  dependencies : [gait_base_dep, gait_model_dep, gait_sim_dep, gait_kin_dep, lapacke_dep, m_dep])
gait_fit_dep = declare_dependency(link_with : gait_fit_lib,
  include_directories : core_inc,
  dependencies : [gait_base_dep, gait_model_dep, gait_sim_dep, gait_kin_dep, lapacke_dep, m_dep])
