// Explicit instantiations of the templated core for double in 3-D and 2-D (see the extern
// template declarations at the end of each header).
#include "mrnav/mrnav.hpp"
