# unit tests of fit: parameter recovery on a simulated stride, bad input,
# allocation count, features.
fit_synth_lib = static_library('fit_synth', files('fit_synth.c'),
  dependencies : [gait_kin_dep, m_dep])
fit_synth_dep = declare_dependency(link_with : fit_synth_lib,
  include_directories : include_directories('.'))
test('fit_fit', executable('test_fit', 'test_fit.c',
    dependencies : [gait_fit_dep, fit_synth_dep, testutil_dep, alloc_count_dep, cmocka_dep, m_dep]),
  env : test_env, suite : ['unit', 'fit'], timeout : 60)
# the fit's mass scales and sigmas against a `gait synth` population whose
# masses are the table's (printed: the sigmas are statistical)
test('fit_calibration', executable('test_fit_calibration', 'test_fit_calibration.c',
    dependencies : [gait_fit_dep, gait_kin_dep, gait_io_dep, testutil_dep, m_dep]),
  depends : gait_exe, env : test_env, suite : ['unit', 'fit'], timeout : 120)
