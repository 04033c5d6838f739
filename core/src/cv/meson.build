# The OpenCV shim: C++17 behind extern "C" headers, the only C++ in core.
#   plot.cpp  - line plots to PNG (gait/plot.h)            [simulation work]
#   stats.cpp - PCA, LDA, whitening, matching peers (gait/cvstats.h) [identification work]
gait_cv_lib = static_library('gait_cv',
  files('plot.cpp', 'stats.cpp'),
  include_directories : core_inc,
  cpp_args : cxx.get_supported_arguments(['-Wno-deprecated-enum-enum-conversion', '-Wno-missing-declarations']),
  dependencies : [gait_base_dep, opencv_dep])
gait_cv_dep = declare_dependency(link_with : gait_cv_lib,
  include_directories : core_inc, dependencies : [gait_base_dep, opencv_dep])
