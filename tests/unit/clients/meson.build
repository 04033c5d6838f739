# unit tests of the `gait` command's behaviour on bad input and full disks
# (some hundred runs of gait: exit codes, messages, JSON)
test('cli_output', executable('test_cli_output', 'test_cli_output.c',
    dependencies : [testutil_dep]),
  depends : gait_exe, env : test_env, suite : ['unit', 'clients'], timeout : 120)
# `gait report` on simulated walkers: figures, embedded plots, bad input
test('cli_report', executable('test_cli_report', 'test_report.c',
    dependencies : [testutil_dep, m_dep]),
  depends : gait_exe, env : test_env, suite : ['unit', 'clients'], timeout : 120)
# the text stream of `gait bridge` (clients/bridgein.c), parsed alone
test('cli_bridgein', executable('test_bridgein',
    'test_bridgein.c', meson.project_source_root() / 'clients' / 'bridgein.c',
    include_directories : [gait_client_inc],
    dependencies : [cmocka_dep, gaitproto_dep, m_dep]),
  env : test_env, suite : ['unit', 'clients'], timeout : 30)
# QTM's real-time protocol (clients/qtmrt.c): parameters, data packets,
# framing, parsed alone
test('cli_qtmrt', executable('test_qtmrt',
    'test_qtmrt.c', meson.project_source_root() / 'clients' / 'qtmrt.c',
    include_directories : [gait_client_inc],
    dependencies : [cmocka_dep, gaitproto_dep, xml_dep, m_dep]),
  env : test_env, suite : ['unit', 'clients'], timeout : 30)
# QTM's force plates into the lab's (clients/qtmforce.c): the frame and sign
# found, a frame's interval averaged, against values known in the lab
test('cli_qtmforce', executable('test_qtmforce',
    'test_qtmforce.c', meson.project_source_root() / 'clients' / 'qtmforce.c',
    include_directories : [gait_client_inc],
    dependencies : [cmocka_dep, gaitcore_dep, gaitproto_dep, m_dep]),
  env : test_env, suite : ['unit', 'clients'], timeout : 30)
# `gait eval deviation --dataset fgdi --sides`: side attribution per walker
# against a side table, on a synthetic table of known truth; bad use
test('cli_eval_sides', executable('test_cli_eval_sides', 'test_eval_sides.c',
    dependencies : [testutil_dep, m_dep]),
  depends : gait_exe, env : test_env, suite : ['unit', 'clients'], timeout : 60)
