# unit tests of dds: test(..., suite : ['unit', 'dds'], timeout : ...)
