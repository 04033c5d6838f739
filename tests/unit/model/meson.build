# unit tests of core/src/model (suite unit, model). They link the model area
# alone (not gaitcore_dep) so that they build while other areas are mid-edit.
model_test_dep = declare_dependency(
  include_directories : include_directories('.', '../../common'),
  sources : files('../../common/testutil.c', 'model_testlib.c'),
  dependencies : [gait_model_dep, m_dep])

test('model', executable('test_model', 'test_model.c',
    files('../../common/alloc_count.c'),
    dependencies : [model_test_dep, cmocka_dep]),
  env : test_env, suite : ['unit', 'model'], timeout : 60)

# Independent oracle: the same chain written as MJCF and loaded by MuJoCo.
# Without MuJoCo the program exits 77 (skip).
model_mujoco_args = mujoco_dep.found() ? ['-DGAIT_HAVE_MUJOCO=1'] : []
test('model_mujoco', executable('test_model_mujoco',
    files('test_model_mujoco.c', 'mjchain.c'),
    c_args : model_mujoco_args,
    dependencies : [model_test_dep, cmocka_dep, mujoco_dep]),
  env : test_env, suite : ['unit', 'model'], timeout : 60)
