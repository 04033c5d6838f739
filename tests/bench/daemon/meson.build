# bench tests of daemon: test(..., suite : ['bench', 'daemon'], timeout : ...)
