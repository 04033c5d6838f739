# core/src/io: the trial in memory and the file readers/writers.
#   trial.c      gait_trial (gait/trial.h)
#   ioutil.c     internal: capped file reads, line cursor, number parsing
#   kinect.c     Kinect v2 CSV (UCalgary) reader, dataset scan (gait/kinect.h)
#   trc.c        OpenSim TRC markers, MOT/STO tables, GRF -> plates (gait/trc.h)
#   winter.c     Winter's Table A.1 (gait/winter.h)
#   c3d.c        C3D reader, header and parameter access (gait/c3d.h)
#   c3d_write.c  C3D writer (gait/c3d.h)
#   fgdi.c       FGDI stride tables (gait/fgdi.h)
#   io.c         gait_trial_read: format detection and dispatch (gait/io.h)
#   subject.c    Vicon subject parameters, .mp and .vsk (gait/subject.h; libxml2)
gait_io_srcs = files(
  'trial.c',
  'ioutil.c',
  'kinect.c',
  'trc.c',
  'winter.c',
  'c3d.c',
  'c3d_write.c',
  'fgdi.c',
  'io.c',
  'subject.c',
)
gait_io_lib = static_library('gait_io',
  gait_io_srcs,
  include_directories : core_inc,
  c_args : core_c_args,
  dependencies : [gait_base_dep, m_dep, xml_dep])
gait_io_dep = declare_dependency(link_with : gait_io_lib,
  include_directories : core_inc, dependencies : [gait_base_dep, m_dep, xml_dep])
