# unit tests of id: test(..., suite : ['unit', 'id'], timeout : ...)
