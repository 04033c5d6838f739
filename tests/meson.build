# tests/: unit (cmocka), data-driven checks on ../shared/data (GAIT_DATA),
# integration (real gaitd, real DDS on loopback), fuzz targets, benchmarks.
#
# Every test gets the loopback Cyclone configuration; DDS tests also get a
# domain id of their own (see tests/integration). GAIT_DATA passes through
# from the environment; tests that need it exit 77 (skip) with a message
# when it is unset or absent.
test_env = environment()
test_env.set('CYCLONEDDS_URI', loopback_uri)
test_env.set('GAIT_SOURCE_ROOT', meson.project_source_root())
test_env.set('GAIT_BUILD_ROOT', meson.project_build_root())
test_env.set('ASAN_OPTIONS', 'detect_leaks=1:abort_on_error=1')
test_env.set('UBSAN_OPTIONS', 'print_stacktrace=1:halt_on_error=1')

# The project's shell scripts (the bootstrap, CI, the DDS Security kit)
# under shellcheck, every warning an error.
shellcheck = find_program('shellcheck', required : false)
if shellcheck.found()
  test('shellcheck', shellcheck,
    args : ['--severity=info', '--external-sources',
            meson.project_source_root() / 'deploy' / 'bootstrap.sh',
            meson.project_source_root() / '.ci' / 'run',
            meson.project_source_root() / 'deploy' / 'security' / 'gait-security-kit'],
    suite : ['unit'],
    timeout : 60)
endif

subdir('common')
subdir('unit')
subdir('data')
subdir('fuzz')
subdir('integration')
if get_option('benchmarks')
  subdir('bench')
endif
