# unit tests of proto/ over Cyclone DDS on loopback (domain ids 41..49).
test('dds_frame_roundtrip', executable('test_frame_roundtrip', 'test_frame_roundtrip.c',
    dependencies : [gaitproto_dep, cmocka_dep]),
  env : test_env, suite : ['unit', 'dds'], timeout : 30)
