# data tests of fit (suite data, fit): fits on Winter's Table A.1 and Kinect
# strides and newwalk.c3d of GAIT_DATA; exits 77 (skip) when GAIT_DATA is absent.
test('fit_data', executable('test_fit_data', files('test_fit_data.c', '../../common/testutil.c'),
    include_directories : include_directories('../../common'),
    dependencies : [gait_fit_dep, gait_kin_dep, gait_io_dep, m_dep]),
  env : test_env, suite : ['data', 'fit'], timeout : 120)
# cli: `gait fit` end to end (exit codes, text, JSON, 5 links, a prosthesis)
test('fit_cli', find_program('sh'),
  args : [files('cli_fit.sh'), gait_exe],
  suite : ['data', 'fit'], timeout : 60, env : test_env)
