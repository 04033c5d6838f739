# data tests of id: test(..., suite : ['data', 'id'], timeout : ...)
