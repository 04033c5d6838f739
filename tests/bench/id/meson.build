# bench tests of id: test(..., suite : ['bench', 'id'], timeout : ...)
