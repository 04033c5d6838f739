# Placeholder until the area has sources: replace with a static_library
# gait_cv_lib and its gait_cv_dep.
gait_cv_dep = declare_dependency(dependencies : [gait_base_dep])
