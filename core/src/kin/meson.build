# Placeholder until the area has sources: replace with a static_library
# gait_kin_lib and its gait_kin_dep.
gait_kin_dep = declare_dependency(dependencies : [gait_base_dep])
