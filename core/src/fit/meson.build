# Placeholder until the area has sources: replace with a static_library
# gait_fit_lib and its gait_fit_dep.
gait_fit_dep = declare_dependency(dependencies : [gait_base_dep])
