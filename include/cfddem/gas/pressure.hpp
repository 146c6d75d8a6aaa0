// The pressure-correction system: a 7-point SPD operator on the pressure DMDA, solved with KSP.
// Default: CG with PCMG (V-cycles, cell-centred trilinear prolongation, Galerkin coarse operators,
// Chebyshev-Jacobi smoothing), levels chosen from the grid's divisibility; on a grid one cell across of at
// most kDirectMaxCells cells, CG with a direct Cholesky factorisation (PCREDUNDANT in parallel). Everything can
// be overridden with PETSc options (-ksp_type, -pc_type, -mg_levels_*).
#pragma once
#include <petscksp.h>

#include <string>

#include "cfddem/grid/grid.hpp"

namespace cfddem::gas {

class PressureSolver {
 public:
  // Collective. singular: the operator has the constants as null space (incompressible, no outlet).
  PressureSolver(const grid::Grid& g, Real rtol, Real atol, bool singular);
  ~PressureSolver();
  PressureSolver(const PressureSolver&) = delete;
  PressureSolver& operator=(const PressureSolver&) = delete;

  Mat matrix() const { return A_; }
  Vec rhs() const { return b_; }
  Vec solution() const { return x_; }
  // Collective: assemble A (values already set with MatSetValuesStencil) and solve A x = b. With
  // reuse_pc the preconditioner of the previous solve is kept (outer iterations change A only a little).
  // Returns the iteration count; throws on divergence.
  Int solve(bool reuse_pc = false);
  Int levels() const { return levels_; }
  // The preconditioner in use, for the run's header: "direct (Cholesky, nested dissection)", "multigrid, N levels",
  // or PETSc's name of the type chosen with -pc_type.
  std::string describe() const;
  static constexpr long long kDirectMaxCells = 12000;
  Real last_solve_seconds() const { return last_seconds_; }

 private:
  const grid::Grid& g_;
  bool ptap_in_order_ = false;  // set PETSc's all-at-once PtAP while the preconditioner is set up (see .cpp)
  Mat A_ = nullptr;
  Vec b_ = nullptr, x_ = nullptr;
  KSP ksp_ = nullptr;
  MatNullSpace nullspace_ = nullptr;
  Int levels_ = 1;
  bool direct_ = false;
  Real last_seconds_ = 0;
};

}  // namespace cfddem::gas
