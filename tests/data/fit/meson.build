# data tests of fit
