# bench tests of kin: test(..., suite : ['bench', 'kin'], timeout : ...)
