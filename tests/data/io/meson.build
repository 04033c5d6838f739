# data tests of io (suite data, io): every reader on the real files of
# GAIT_DATA; each test exits 77 (skip) when GAIT_DATA is absent.
#   test_kinect_data   every Kinect GeometricPositions file (scan + read)
#   test_text_data     OpenSim TRC, MOT, STO; GRF -> plates; Winter's table
#   test_c3d_data      every C3D file: variants, BTK's expected values,
#                      malformed files, body weight from the plates, events
#   test_inspect_data  `gait inspect`: --csv equal across processor
#                      variants, --json, exit codes (runs clients/gait)
foreach name : ['kinect_data', 'text_data', 'c3d_data']
  test('io_' + name,
    executable('test_io_' + name, files('test_' + name + '.c'),
      dependencies : [gaitcore_dep, testutil_dep, m_dep]),
    suite : ['data', 'io'], timeout : 60, env : test_env)
endforeach
test('io_inspect_data',
  executable('test_io_inspect_data', files('test_inspect_data.c'),
    dependencies : [testutil_dep, m_dep]),
  depends : gait_exe,
  suite : ['data', 'io'], timeout : 60, env : test_env)
