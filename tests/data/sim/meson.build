# data tests of sim: test(..., suite : ['data', 'sim'], timeout : ...)
