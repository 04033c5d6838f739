# data tests of kin: test(..., suite : ['data', 'kin'], timeout : ...)
