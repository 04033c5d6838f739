// OpenCV plotting shim (gait/plot.h); filled in by the simulation work.
#include "gait/error.h"
