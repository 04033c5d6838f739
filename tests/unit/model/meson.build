# unit tests of model: test(..., suite : ['unit', 'model'], timeout : ...)
