# unit tests of kin: test(..., suite : ['unit', 'kin'], timeout : ...)
