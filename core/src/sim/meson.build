# Placeholder until the area has sources: replace with a static_library
# gait_sim_lib and its gait_sim_dep.
gait_sim_dep = declare_dependency(dependencies : [gait_base_dep])
