# bench tests of fit
