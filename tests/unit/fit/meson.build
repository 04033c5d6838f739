# unit tests of fit: parameter recovery on a simulated stride, bad input,
# allocation count, features.
fit_synth_lib = static_library('fit_synth', files('fit_synth.c'),
  dependencies : [gait_kin_dep, m_dep])
fit_synth_dep = declare_dependency(link_with : fit_synth_lib,
  include_directories : include_directories('.'))
test('fit_fit', executable('test_fit', 'test_fit.c',
    dependencies : [gait_fit_dep, fit_synth_dep, testutil_dep, alloc_count_dep, cmocka_dep, m_dep]),
  env : test_env, suite : ['unit', 'fit'], timeout : 60)
