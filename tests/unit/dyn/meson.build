# unit tests of dyn: test(..., suite : ['unit', 'dyn'], timeout : ...)
