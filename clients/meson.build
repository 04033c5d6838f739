# clients/: the `gait` command. Offline subcommands work on files through
# core/; daemon subcommands talk to gaitd over DDS only.
gait_client_srcs = files(
  'gait.c',
  'cmd_inspect.c',
  'cmd_sim.c',
  'cmd_invdyn.c',
  'cmd_eval.c',
  'cmd_synth.c',
  'cmd_daemon.c',
  'cmd_replay.c',
  'cmd_demo.c',
)
gait_exe = executable('gait', gait_client_srcs,
  dependencies : [gaitcore_dep, gaitproto_dep, thread_dep],
  install : true)
