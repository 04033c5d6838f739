# unit tests of fit
