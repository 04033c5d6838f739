gait_io_lib = static_library('gait_io',
  files('trial.c'),
  include_directories : core_inc,
  dependencies : [gait_base_dep])
gait_io_dep = declare_dependency(link_with : gait_io_lib,
  include_directories : core_inc, dependencies : [gait_base_dep])
