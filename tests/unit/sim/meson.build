# unit tests of sim: test(..., suite : ['unit', 'sim'], timeout : ...)
