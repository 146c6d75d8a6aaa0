#include "cfddem/gas/porous.hpp"
