testutil_dep = declare_dependency(
  include_directories : include_directories('.'),
  sources : files('testutil.c'),
  dependencies : [gaitcore_dep, m_dep])
# A counting allocator: link it into a test to prove that a code path
# allocates nothing (see alloc_count.h). Not usable under ASan, which owns
# malloc; the helpers then report "unavailable" and the test skips that part.
alloc_count_dep = declare_dependency(
  include_directories : include_directories('.'),
  sources : files('alloc_count.c'))
