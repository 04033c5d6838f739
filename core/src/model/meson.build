# core/src/model: the planar 5/7/9-link body model (gait/model.h).
#   model_int.h  internal: the model and data structs, the tree layout
#   bsp.c        body-segment parameters from height and mass (de Leva 1996,
#                Dempster via Winter), gait_model_spec_default
#   model.c      creation, validation, queries, kinematics
#   dynamics.c   mass matrix, bias, forward and inverse dynamics, linearisation
#   contact.c    contacts: rigid plastic impact (the heel-strike map) and
#                forward dynamics with feet held on the ground (double support)
gait_model_srcs = files(
  'bsp.c',
  'model.c',
  'dynamics.c',
  'contact.c',
)
gait_model_lib = static_library('gait_model',
  gait_model_srcs,
  include_directories : core_inc,
  c_args : core_c_args,
  dependencies : [gait_base_dep, m_dep])
gait_model_dep = declare_dependency(link_with : gait_model_lib,
  include_directories : core_inc, dependencies : [gait_base_dep, m_dep])
