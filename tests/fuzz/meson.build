# Fuzz targets, one per reader, with the libFuzzer entry point
# LLVMFuzzerTestOneInput (fuzz_*.c).
#   -Dfuzzing=true  (clang): built with -fsanitize=fuzzer; run them by hand,
#                   e.g. ./fuzz_c3d -max_total_time=600 corpus/
#   -Dfuzzing=false (default): linked with driver.c, which replays the
#                   corpus (the GAIT_DATA files of the format and a built-in
#                   seed) and a few thousand deterministic mutations of it
#                   (truncations, byte flips), at most 4 s; registered as
#                   tests of suite 'fuzz'. Meant for the ASan/UBSan build.
fuzz_targets = ['c3d', 'trc', 'mot', 'kinect', 'winter']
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
else
  foreach name : fuzz_targets
    test('fuzz_' + name,
      executable('fuzz_' + name, files('fuzz_' + name + '.c', 'driver.c'),
        dependencies : [gaitcore_dep, m_dep]),
      suite : ['fuzz', 'io'], timeout : 30, env : test_env)
  endforeach
endif
