# Placeholder until the area has sources: replace with a static_library
# gait_id_lib and its gait_id_dep.
gait_id_dep = declare_dependency(dependencies : [gait_base_dep])
