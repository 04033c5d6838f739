// OpenCV statistics shim (gait/cvstats.h); filled in by the identification work.
#include "gait/error.h"
