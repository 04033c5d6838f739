# bench tests of model: test(..., suite : ['bench', 'model'], timeout : ...)
