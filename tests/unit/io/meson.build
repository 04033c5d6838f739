# unit tests of io: test(..., suite : ['unit', 'io'], timeout : ...)
