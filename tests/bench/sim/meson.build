# bench tests of sim: test(..., suite : ['bench', 'sim'], timeout : ...)
