# data tests of id: the evaluation protocols of `gait eval` on the real
# recordings in GAIT_DATA (skip, exit 77, when it is absent), asserting the
# targets that are met and printing the figures of all of them.
test('id_data_eval', executable('test_id_data_eval', 'test_eval_data.c',
    dependencies : [gaitcore_dep, testutil_dep]),
  env : test_env, suite : ['data', 'id'], timeout : 120, depends : [gait_exe])
test('id_data_normative', executable('test_id_data_normative', 'test_normative_data.c',
    dependencies : [gaitcore_dep, testutil_dep]),
  env : test_env, suite : ['data', 'id'], timeout : 30)
# `gait report` on Kinect, OpenSim and C3D lab recordings: the own-baseline
# figures as gaitd's, the kinetics as gait invdyn's and near OpenSim's
test('id_data_report', executable('test_id_data_report', 'test_report_data.c',
    dependencies : [gaitcore_dep, testutil_dep, m_dep]),
  env : test_env, suite : ['data', 'id'], timeout : 120, depends : [gait_exe])
# the FGDI table through core's reader, and the adult reference `gait
# normative --fgdi` builds from its healthy adults, against slow references
test('id_data_fgdi', executable('test_id_data_fgdi', 'test_fgdi_data.c',
    dependencies : [gaitcore_dep, testutil_dep, m_dep]),
  env : test_env, suite : ['data', 'id'], timeout : 60, depends : [gait_exe])
