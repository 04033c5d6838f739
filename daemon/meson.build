# daemon/: gaitd, the only place with DDS entities, threads, the gallery
# store, configuration and logs. gaitd_lib holds everything but main() so
# that the unit tests (tests/unit/daemon) link the same code.
gaitd_c_args = ['-DGAITD_SYSCONFDIR="@0@"'.format(get_option('prefix') / get_option('sysconfdir'))]
gaitd_deps = [gaitcore_dep, gaitproto_dep, gaitwire_dep, sqlite_dep, thread_dep, m_dep]
if systemd_dep.found()
  gaitd_c_args += ['-DGAITD_HAVE_SYSTEMD=1']
  gaitd_deps += [systemd_dep]
endif
gaitd_lib = static_library('gaitd', files(
    'config.c', 'engine.c', 'log.c', 'notify.c', 'pool.c', 'requests.c', 'store.c',
    'streams.c', 'validate.c', 'refine.c', 'baseline.c', 'kinetics.c'),
  c_args : gaitd_c_args,
  dependencies : gaitd_deps)
gaitd_dep = declare_dependency(link_with : gaitd_lib,
  include_directories : include_directories('.'),
  dependencies : gaitd_deps)
gaitd_exe = executable('gaitd', 'gaitd.c',
  c_args : gaitd_c_args,
  dependencies : [gaitd_dep],
  install : true,
  install_dir : get_option('sbindir'))
