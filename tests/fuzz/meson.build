# Fuzz targets with the libFuzzer entry point LLVMFuzzerTestOneInput
# (fuzz_*.c): one per file reader (the subject files and the FGDI side
# tables too), the static
# calibration, live marker streams (stream = batch), three of gaitd's
# inputs (a capture system's StreamInfo and Frames, a client's
# StrideRecord, the configuration), on the daemon's own code (gaitd_lib),
# the text stream of `gait bridge` and what a QTM real-time server sends it,
# and the body-model fit on a damaged stride (what gaitd's refinement runs).
#   -Dfuzzing=true  (clang): built with -fsanitize=fuzzer; run them by hand,
#                   e.g. ./fuzz_c3d -max_total_time=600 corpus/
#   -Dfuzzing=false (default): linked with driver.c, which replays the
#                   corpus (the GAIT_DATA files of the format and a built-in
#                   seed) and a few thousand deterministic mutations of it
#                   (truncations, byte flips), at most 4 s; registered as
#                   tests of suite 'fuzz'. Meant for the ASan/UBSan build.
fuzz_targets = ['c3d', 'trc', 'mot', 'kinect', 'winter', 'normative', 'fgdi', 'sides', 'static',
  'subject', 'markers']
# name, extra sources, dependencies
fuzz_daemon_targets = [
  ['frames', [meson.project_source_root() / 'clients' / 'synthwalk.c'], [gaitd_dep]],
  ['strides', [], [gaitd_dep]],
  ['config', [], [gaitd_dep]],
  ['bridge', [meson.project_source_root() / 'clients' / 'bridgein.c'], [gaitproto_dep]],
  ['qtm', [meson.project_source_root() / 'clients' / 'qtmrt.c',
           meson.project_source_root() / 'clients' / 'qtmforce.c'], [gaitproto_dep, xml_dep]],
]
# core targets with extra sources: name, sources, suite
fuzz_core_extra_targets = [
  ['fit', [meson.project_source_root() / 'tests' / 'unit' / 'fit' / 'fit_synth.c'], 'fit'],
]
if get_option('fuzzing')
  if cc.get_id() != 'clang'
    error('-Dfuzzing=true needs clang (CC=clang meson setup ...)')
  endif
  foreach name : fuzz_targets
    executable('fuzz_' + name, files('fuzz_' + name + '.c'),
      c_args : ['-fsanitize=fuzzer'],
      link_args : ['-fsanitize=fuzzer'],
      dependencies : [gaitcore_dep, m_dep])
  endforeach
  foreach t : fuzz_core_extra_targets
    executable('fuzz_' + t[0], files('fuzz_' + t[0] + '.c') + t[1],
      c_args : ['-fsanitize=fuzzer'],
      link_args : ['-fsanitize=fuzzer'],
      dependencies : [gaitcore_dep, m_dep])
  endforeach
  foreach t : fuzz_daemon_targets
    executable('fuzz_' + t[0], files('fuzz_' + t[0] + '.c') + t[1],
      c_args : ['-fsanitize=fuzzer'],
      link_args : ['-fsanitize=fuzzer'],
      include_directories : [gait_client_inc],
      dependencies : [gaitcore_dep, m_dep] + t[2])
  endforeach
else
  foreach name : fuzz_targets
    test('fuzz_' + name,
      executable('fuzz_' + name, files('fuzz_' + name + '.c', 'driver.c'),
        dependencies : [gaitcore_dep, m_dep]),
      suite : ['fuzz', 'io'], timeout : 30, env : test_env)
  endforeach
  foreach t : fuzz_core_extra_targets
    test('fuzz_' + t[0],
      executable('fuzz_' + t[0], files('fuzz_' + t[0] + '.c', 'driver.c') + t[1],
        dependencies : [gaitcore_dep, m_dep]),
      suite : ['fuzz', t[2]], timeout : 30, env : test_env)
  endforeach
  foreach t : fuzz_daemon_targets
    test('fuzz_' + t[0],
      executable('fuzz_' + t[0], files('fuzz_' + t[0] + '.c', 'driver.c') + t[1],
        include_directories : [gait_client_inc],
        dependencies : [gaitcore_dep, m_dep] + t[2]),
      suite : ['fuzz', 'daemon'], timeout : 30, env : test_env)
  endforeach
endif
