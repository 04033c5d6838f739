project('gaitid', ['c', 'cpp'],
  version : '0.1.0',
  license : 'Apache-2.0',
  meson_version : '>= 1.0.0',
  default_options : [
    'c_std=c11',
    'cpp_std=c++17',
    'warning_level=3',
    'buildtype=debugoptimized',
    'b_ndebug=if-release',
  ])

cc = meson.get_compiler('c')
cxx = meson.get_compiler('cpp')

# POSIX interfaces (clock_gettime, strdup, ...) under -std=c11.
add_project_arguments('-D_POSIX_C_SOURCE=200809L', '-D_DEFAULT_SOURCE', language : ['c', 'cpp'])
add_project_arguments(cc.get_supported_arguments([
    '-Wshadow', '-Wstrict-prototypes', '-Wmissing-prototypes', '-Wno-unused-parameter',
    '-Wvla', '-Wformat=2', '-Wno-format-nonliteral']), language : 'c')
# -Dfuzzing=true: every object carries libFuzzer's coverage counters (the
# targets add -fsanitize=fuzzer for the entry point); without them the
# fuzzer sees only the target's own few edges and mutates blindly.
if get_option('fuzzing')
  add_project_arguments('-fsanitize=fuzzer-no-link', language : ['c', 'cpp'])
endif

m_dep = cc.find_library('m', required : true)
thread_dep = dependency('threads')
ddsc_dep = dependency('CycloneDDS', required : true)
opencv_dep = dependency('opencv4', required : true, include_type : 'system')  # its headers' warnings are not ours (clang -Wpedantic)
sqlite_dep = dependency('sqlite3', required : true)
lapacke_dep = dependency('lapacke', required : true)
cjson_dep = dependency('libcjson', required : true)  # Schwartz2008.json (normative curves)
xml_dep = dependency('libxml-2.0', required : true)  # Vicon .vsk subject files
systemd_dep = dependency('libsystemd', required : false)
cmocka_dep = dependency('cmocka', required : get_option('tests'))
mujoco_dep = cc.find_library('mujoco', has_headers : ['mujoco/mujoco.h'], required : false)
idlc = find_program('idlc', required : true)

subdir('core')
subdir('proto')
subdir('daemon')
subdir('clients')
subdir('deploy')
if get_option('tests').allowed()
  subdir('tests')
endif

summary({
  'tests' : get_option('tests').allowed(),
  'benchmarks' : get_option('benchmarks'),
  'fuzzing (libFuzzer)' : get_option('fuzzing'),
  'MuJoCo oracle' : mujoco_dep.found(),
  'systemd notify' : systemd_dep.found(),
}, section : 'gaitid')
