# Placeholder until the area has sources: replace with a static_library
# gait_dyn_lib and its gait_dyn_dep.
gait_dyn_dep = declare_dependency(dependencies : [gait_base_dep])
