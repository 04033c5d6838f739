# clients/: the `gait` command. Offline subcommands work on files through
# core/; daemon subcommands talk to gaitd over DDS only.
gait_client_srcs = files(
  'gait.c',
  'cmd_inspect.c',
  'cmd_calibrate.c', # a session's standing trial (Plug-in Gait static calibration)
  'cmd_sim.c',
  'cmd_invdyn.c',
  'cmd_fit.c',
  'dynsession.c',  # the inverse-dynamics pipeline of a trial (invdyn, report)
  'kinopts.c',     # hip centre and subject measurement options (inspect, invdyn, report)
  'cmd_eval.c',
  'eval_data.c',      # gait eval's datasets as strides (Kinect, C3D folder, FGDI table)
  'eval_identify.c',  # gait eval identify: the identification protocol
  'eval_deviation.c', # gait eval deviation: the deviation protocols
  'cmd_synth.c',
  'cmd_normative.c',
  'cmd_report.c',
  'reportfit.c',   # gait report --fit: the session's strides fitted as one walk
  'cmd_daemon.c',
  'cmd_replay.c',
  'cmd_bridge.c',
  'bridgein.c',    # the text stream of `gait bridge` (also in its unit test and fuzz target)
  'qtmrt.c',       # QTM's real-time protocol, `gait bridge --qtm` (also in its unit test and fuzz target)
  'qtmforce.c',    # QTM's force plates into the lab's, `gait bridge --qtm` (also in its unit test)
  'cmd_demo.c',
  'ddsclient.c',   # shared DDS plumbing of the daemon commands, replay, demo
  'replay.c',      # the frame publisher behind `gait replay` and `gait demo`
  'synthwalk.c',   # built-in synthetic walkers (demo fallback without data)
)

gait_client_args = [
  '-DGAIT_LOOPBACK_XML="@0@"'.format(meson.project_source_root() / 'deploy' / 'cyclonedds' / 'loopback.xml'),
]

# The DDS plumbing, replay engine and synthetic walkers, also compiled into
# the integration tests and the daemon benchmark (tests/integration,
# tests/bench/daemon).
gait_ddsclient_srcs = files('ddsclient.c', 'dynsession.c', 'replay.c', 'synthwalk.c')
gait_client_inc = include_directories('.')

gait_exe = executable('gait', gait_client_srcs,
  c_args : gait_client_args,
  dependencies : [gaitcore_dep, gaitproto_dep, gaitwire_dep, thread_dep, xml_dep],
  install : true)
