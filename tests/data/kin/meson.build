# data tests of kin (suite data, kin): the pipeline on the real recordings
# of GAIT_DATA (Kinect runs, C3D events, force plates, OpenSim, Winter);
# exits 77 (skip) when GAIT_DATA is absent.
test('kin_data', executable('test_kin_data', files('test_kin_data.c', '../../common/testutil.c'),
    include_directories : include_directories('../../common'),
    dependencies : [gait_kin_dep, gait_io_dep, m_dep]),
  depends : gait_exe, env : test_env, suite : ['data', 'kin'], timeout : 60)
