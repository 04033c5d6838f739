# unit tests of the `gait` command's behaviour on bad input and full disks
test('cli_output', executable('test_cli_output', 'test_cli_output.c',
    dependencies : [testutil_dep]),
  depends : gait_exe, env : test_env, suite : ['unit', 'clients'], timeout : 60)
# `gait report` on simulated walkers: figures, embedded plots, bad input
test('cli_report', executable('test_cli_report', 'test_report.c',
    dependencies : [testutil_dep, m_dep]),
  depends : gait_exe, env : test_env, suite : ['unit', 'clients'], timeout : 120)
