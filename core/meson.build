# core/: the science, a C11 library (C++17 only in the OpenCV shim, src/cv).
# Each area under src/ is a static library of its own, so that one area can
# be built and tested while another is being worked on; gaitcore_dep links
# them all.
core_inc = include_directories('include', 'src')
core_c_args = ['-DGAIT_VERSION_STRING="@0@"'.format(meson.project_version())]

subdir('include')
subdir('src')

gaitcore_dep = declare_dependency(
  dependencies : [gait_base_dep, gait_cv_dep, gait_model_dep, gait_io_dep, gait_kin_dep,
                  gait_sim_dep, gait_dyn_dep, gait_fit_dep, gait_id_dep])
