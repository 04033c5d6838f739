# Integration tests: the real gaitd, real DDS on loopback, a domain id each.
