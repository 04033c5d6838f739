# Benchmark of gaitd over loopback DDS (suite 'bench'): frames/s ingested
# from N streams at 100 Hz (ramped, largest N without loss), stride-to-result
# latency p50/p99, resident memory per stream. One JSON object per line.
# Uses the integration harness (tests/integration: it_dep).
if is_variable('it_dep')
  bench_daemon = executable('bench_daemon', 'bench_daemon.c',
    dependencies : [it_dep, testutil_dep])
  benchmark('bench_daemon', bench_daemon,
    args : [gaitd_exe, gait_exe, '70'],
    env : test_env,
    suite : ['bench', 'daemon'],
    timeout : 120)
  # The same under DDS Security (the site kit's governance: discovery and
  # every sample encrypted, submessages signed); names prefixed secure_.
  benchmark('bench_daemon_secure', bench_daemon,
    args : [gaitd_exe, gait_exe, '71', 'secure'],
    env : test_env,
    suite : ['bench', 'daemon'],
    timeout : 120)
  # ... with the kit's --frames payload (the frames' reliability
  # submessages not signed).
  benchmark('bench_daemon_secure_payload', bench_daemon,
    args : [gaitd_exe, gait_exe, '74', 'secure-payload'],
    env : test_env,
    suite : ['bench', 'daemon'],
    timeout : 120)
endif
