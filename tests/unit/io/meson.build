# unit tests of io (suite unit, io): parsers on synthetic buffers and small
# files written by the tests to a temporary folder.
#   test_kinect  Kinect CSV reader
#   test_text    TRC, MOT/STO, GRF -> plates, Winter, format dispatch
#   test_c3d     C3D: parameter types, processors, storage, plates, events,
#                malformed files, writer round trip (c3dbuild.c makes files
#                independently of the library's writer)
#   test_fgdi    FGDI stride tables: columns by name, keys, malformed tables
#   test_subject Vicon subject parameters (.mp, .vsk): values, malformed files
iotest_lib = static_library('iotest', files('iotest.c', 'c3dbuild.c'))
iotest_dep = declare_dependency(link_with : iotest_lib, include_directories : include_directories('.'))

foreach name : ['kinect', 'text', 'c3d', 'fgdi', 'subject']
  test('io_' + name,
    executable('test_io_' + name, files('test_' + name + '.c'),
      dependencies : [gaitcore_dep, testutil_dep, cmocka_dep, iotest_dep, m_dep]),
    suite : ['unit', 'io'], timeout : 30, env : test_env)
endforeach
