// Properties are header-only; this unit keeps the module's library non-empty and the header compiled.
#include "cfddem/gas/properties.hpp"
