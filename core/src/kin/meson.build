# kinematics: canonical joints, sagittal frame, filters, events, strides,
# batch and streaming pipelines (public header gait/kin.h).
# optimization=3: the streaming benchmark gains ~12 % (loop vectorisation of
# the projection and filter lanes); no fast-math, results are unchanged.
gait_kin_lib = static_library('gait_kin',
  files('analyse.c', 'dims.c', 'filter.c', 'joints.c', 'pipeline.c', 'sagittal.c', 'static.c',
        'stream.c'),
  include_directories : core_inc,
  override_options : ['optimization=3'],
  dependencies : [gait_base_dep, gait_io_dep, m_dep])
gait_kin_dep = declare_dependency(link_with : gait_kin_lib,
  include_directories : core_inc, dependencies : [gait_base_dep, gait_io_dep, m_dep])
