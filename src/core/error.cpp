#include "cfddem/core/error.hpp"

#include <sstream>

namespace cfddem {

void throw_petsc(PetscErrorCode ierr, const char* call, const char* file, int line) {
  const char* text = nullptr;
  PetscErrorMessage(ierr, &text, nullptr);
  std::ostringstream os;
  os << call << " failed (" << (text ? text : "unknown error") << ", code " << ierr << ") at " << file
     << ":" << line;
  throw Error(os.str());
}

}  // namespace cfddem
