# data tests of dyn (suite data, dyn): inverse dynamics checked on ground
# truth in GAIT_DATA; each exits 77 (skip) when GAIT_DATA is absent.
#   bmc      simulated running, true moments (2 % RMS of peak)
#   opensim  subject01 walk vs OpenSim ID (r >= 0.9), COM force vs kinematics (1 cm RMS)
#   pig      gait-pig.c3d vs its Plug-in Gait moments (r >= 0.9)
#   cli      `gait invdyn` end to end (exit codes, text, JSON, CSV, --compare)
#   origin   the same walk with the lab moved and turned: the same moments
#   stride   one stride on its own (estimated forces) against the allocating
#            path (1e-9) and subject01's plates (J2 within 25 %), no malloc
foreach name : ['bmc', 'opensim', 'pig', 'origin']
  test('dyn_' + name,
    executable('test_dyn_' + name, files('test_' + name + '.c'),
      dependencies : [gaitcore_dep, testutil_dep, m_dep]),
    suite : ['data', 'dyn'], timeout : 60, env : test_env)
endforeach
test('dyn_cli', find_program('sh'),
  args : [files('cli_invdyn.sh'), gait_exe],
  suite : ['data', 'dyn'], timeout : 60, env : test_env)
test('dyn_stride',
  executable('test_dyn_stride', files('test_stride.c', 'subject01.c'),
    dependencies : [gaitcore_dep, testutil_dep, alloc_count_dep, m_dep]),
  suite : ['data', 'dyn'], timeout : 60, env : test_env)
# kinect_cop: the estimated centre of pressure of Kinect strides held on the
# foot (flags, counts, the trunk residual, peak ankle moments)
test('dyn_kinect_cop',
  executable('test_dyn_kinect_cop', files('test_kinect_cop.c'),
    dependencies : [gaitcore_dep, testutil_dep, m_dep]),
  suite : ['data', 'dyn'], timeout : 60, env : test_env)
# live_plates: a capture system's unassigned plates given to the feet frame
# by frame (gait_dyn_live_plates_frame) against the offline assignment
test('dyn_live_plates',
  executable('test_dyn_live_plates', files('test_live_plates.c', 'subject01.c'),
    dependencies : [gaitcore_dep, testutil_dep, alloc_count_dep, m_dep]),
  suite : ['data', 'dyn'], timeout : 60, env : test_env)
