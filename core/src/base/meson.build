gait_base_lib = static_library('gait_base',
  files('error.c', 'la.c'),
  include_directories : core_inc,
  c_args : core_c_args,
  dependencies : [m_dep])
gait_base_dep = declare_dependency(link_with : gait_base_lib,
  include_directories : core_inc, dependencies : [m_dep])
