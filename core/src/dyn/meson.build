# core/src/dyn: inverse dynamics with ground reaction forces, joint power and
# work, the energy criteria J2..J4 and centre-of-mass energetics
# (gait/invdyn.h).
#   invdyn.c     Newton-Euler kernel, trial pipeline (filter, differentiate,
#                plates -> feet, force estimation, legs bottom-up, trunk)
#   energy.c     criteria, centre of mass from the forces, energetics,
#                stride summaries, two-session comparison
#   dyn_model.c  segment parameters from a gait/model.h spec
#   dyn_kin.c    motion from the gait/kin.h pipeline
gait_dyn_lib = static_library('gait_dyn',
  files('invdyn.c', 'energy.c', 'dyn_model.c', 'dyn_kin.c'),
  include_directories : core_inc,
  c_args : core_c_args,
  dependencies : [gait_base_dep, gait_model_dep, gait_io_dep, gait_kin_dep, m_dep])
gait_dyn_dep = declare_dependency(link_with : gait_dyn_lib,
  include_directories : core_inc,
  dependencies : [gait_base_dep, gait_model_dep, gait_io_dep, gait_kin_dep, m_dep])
