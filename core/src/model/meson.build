# Placeholder until the area has sources: replace with a static_library
# gait_model_lib and its gait_model_dep.
gait_model_dep = declare_dependency(dependencies : [gait_base_dep])
