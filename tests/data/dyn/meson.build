# data tests of dyn: test(..., suite : ['data', 'dyn'], timeout : ...)
