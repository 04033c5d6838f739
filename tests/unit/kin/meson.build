# unit tests of kin (suite unit, kin): filters against the analytic
# response and published coefficients, gap filling, sagittal frame and
# events on a synthetic walker in rotated lab frames, streaming = batch.
kin_synth_lib = static_library('kin_synth', files('kin_synth.c', '../../common/testutil.c'),
  include_directories : [core_inc, include_directories('.', '../../common')],
  dependencies : [m_dep])
kin_synth_dep = declare_dependency(link_with : kin_synth_lib,
  include_directories : include_directories('.', '../../common'))

test('kin', executable('test_kin', files('test_kin.c'),
    dependencies : [gait_kin_dep, gait_io_dep, kin_synth_dep, alloc_count_dep, cmocka_dep, m_dep]),
  env : test_env, suite : ['unit', 'kin'], timeout : 30)

# Static trial calibration (Plug-in Gait's widths, wand offsets, tibial
# torsion, foot offsets) against a constructed subject, and a walk's chord
# centres from its offsets.
test('kin_static', executable('test_kin_static', files('test_static.c'),
    dependencies : [gait_kin_dep, gait_io_dep, kin_synth_dep, cmocka_dep, m_dep]),
  depends : gait_exe, env : test_env, suite : ['unit', 'kin'], timeout : 60)

# Every allocation of core's entry points failed in turn (tests/common/
# alloc_count's failure injection): GAIT_ENOMEM or a worked-around failure,
# never a crash. Skipped under AddressSanitizer.
test('oom_sweep', executable('test_oom', files('test_oom.c'),
    dependencies : [gaitcore_dep, kin_synth_dep, alloc_count_dep, cmocka_dep, m_dep]),
  env : test_env, suite : ['unit', 'kin'], timeout : 120)
