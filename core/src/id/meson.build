# id/: signatures, learned matching space and gallery, open-set
# identification, deviation scores, evaluation figures.
#
# The brute-force distance kernel (match.c) is built at -O3 on its own so
# that GCC vectorises it; the rest at the project's optimisation level.
gait_id_match_lib = static_library('gait_id_match',
  files('match.c'),
  include_directories : core_inc,
  c_args : core_c_args + ['-O3'],
  dependencies : [gait_base_dep])

gait_id_lib = static_library('gait_id',
  files('idutil.c', 'signature.c', 'sig_kin.c', 'idmodel.c', 'gallery.c', 'metrics.c', 'normative.c',
        'deviation.c', 'dev_kin.c', 'dev_legs.c', 'dev_own.c'),
  include_directories : core_inc,
  c_args : core_c_args,
  link_with : [gait_id_match_lib],
  dependencies : [gait_base_dep, gait_cv_dep, gait_kin_dep, cjson_dep, m_dep])
gait_id_dep = declare_dependency(link_with : [gait_id_lib, gait_id_match_lib],
  include_directories : core_inc,
  dependencies : [gait_base_dep, gait_cv_dep, gait_kin_dep, cjson_dep, m_dep])
