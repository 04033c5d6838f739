# unit tests of id: matcher, OpenCV shim, metrics, identification model,
# gallery and fusion, deviation scores.
id_unit_tests = {
  'id_match' : 'test_match.c',
  'id_signature' : 'test_signature.c',
  'id_cvstats' : 'test_cvstats.c',
  'id_metrics' : 'test_metrics.c',
  'id_ident' : 'test_ident.c',
  'id_deviation' : 'test_deviation.c',
}
foreach name, src : id_unit_tests
  test(name, executable('test_' + name, src,
      dependencies : [gaitcore_dep, testutil_dep, alloc_count_dep, cmocka_dep]),
    env : test_env, suite : ['unit', 'id'], timeout : 30)
endforeach
# `gait eval --dataset c3d` on a synthetic folder written by the C3D writer
test('id_eval_c3d', executable('test_id_eval_c3d',
    'test_eval_c3d.c', meson.project_source_root() / 'clients' / 'synthwalk.c',
    include_directories : gait_client_inc,
    dependencies : [gaitcore_dep, testutil_dep]),
  env : test_env, suite : ['unit', 'id'], timeout : 60, depends : [gait_exe])
