# benchmark of the `gait bridge` text parser (suite bench): lines per second
# of 14 joints, and frames per second of 21 markers parsed and turned into
# joint centres (beside the batch joints), and QTM's data packets of 77
# markers (beside the same frames as text), and its force plates' packets
# parsed and windowed (beside the bare mean), CPU time; prints JSON lines.
benchmark('bridge_parse', executable('bench_bridge', files('bench_bridge.c',
    meson.project_source_root() / 'clients' / 'bridgein.c',
    meson.project_source_root() / 'clients' / 'qtmrt.c',
    meson.project_source_root() / 'clients' / 'qtmforce.c'),
    include_directories : [gait_client_inc],
    dependencies : [gaitproto_dep, gaitcore_dep, xml_dep, testutil_dep, m_dep]),
  env : test_env, suite : ['bench', 'clients'], timeout : 60)
