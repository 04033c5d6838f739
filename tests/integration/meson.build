# Integration tests: the real gaitd, real DDS on loopback, a domain id each.
#
# Each test is a C program (harness: proc.c starts gaitd as a child with a
# temporary state directory, waits for sd_notify READY=1 / DaemonStatus,
# kills it by PID at exit or on any failure; ithelp.c: DDS helpers on the
# client's plumbing; qtmfake.c: a QTM real-time server on 127.0.0.1) run as `test gaitd gait domain`. CYCLONEDDS_URI comes
# from test_env (deploy/cyclonedds/loopback.xml).
if is_variable('gaitd_exe')
  it_lib = static_library('gait_it',
    files('proc.c', 'ithelp.c', 'qtmfake.c') + gait_ddsclient_srcs,
    c_args : gait_client_args,
    include_directories : [gait_client_inc],
    dependencies : [gaitcore_dep, gaitproto_dep, gaitwire_dep, thread_dep])
  it_dep = declare_dependency(link_with : it_lib,
    include_directories : [gait_client_inc, include_directories('.')],
    dependencies : [gaitcore_dep, gaitproto_dep, gaitwire_dep, thread_dep])

  # name, source, domain id, timeout (s), extra dependencies
  it_tests = [
    ['roundtrip', 'it_roundtrip.c', 61, 150, []],
    ['streams20', 'it_streams.c', 62, 150, []],
    ['malformed', 'it_malformed.c', 63, 120, []],
    ['kill9', 'it_kill9.c', 64, 150, [sqlite_dep]],
    ['sigterm', 'it_sigterm.c', 65, 90, []],
    ['demo', 'it_demo.c', 66, 240, []],
    ['store_full', 'it_store_full.c', 60, 240, []],
    ['backup', 'it_backup.c', 59, 180, []],
    ['reload', 'it_reload.c', 58, 120, []],
    ['refine_late', 'it_refine_late.c', 57, 150, []],
    ['own_baseline', 'it_own_baseline.c', 56, 150, []],
    ['security', 'it_security.c', 73, 150, []],
    ['bridge', 'it_bridge.c', 75, 150, []],
    ['bridge_markers', 'it_bridge_markers.c', 76, 150, []],
    ['live_batch', 'it_live_batch.c', 77, 200, []],
    ['live_rescore', 'it_live_rescore.c', 78, 300, []],
    ['bridge_qtm', 'it_bridge_qtm.c', 79, 240, []],
    ['delete_now', 'it_delete_now.c', 91, 180, []],
    ['stream_end', 'it_stream_end.c', 92, 180, []],
  ]
  foreach t : it_tests
    exe = executable('it_' + t[0], t[1],
      dependencies : [it_dep] + t[4])
    test('integration_' + t[0], exe,
      args : [gaitd_exe, gait_exe, t[2].to_string()],
      env : test_env,
      # all but the demo (minutes when instrumented) and the DDS Security
      # test (its time goes to the handshakes inside Cyclone's uninstrumented
      # plugins; gaitd's code paths are the plain ones) run again under the
      # sanitizers (deploy/bootstrap.sh test)
      suite : t[0] in ['demo', 'security', 'live_batch', 'live_rescore'] ? ['integration'] : ['integration', 'sanitize'],
      timeout : t[3],
      depends : [gaitd_exe, gait_exe])
  endforeach
else
  message('tests/integration: gaitd not built yet (no gaitd_exe), integration tests disabled')
endif
