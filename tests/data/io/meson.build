# data tests of io: test(..., suite : ['data', 'io'], timeout : ...)
