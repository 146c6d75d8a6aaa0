#include "cfddem/gas/pressure.hpp"

#include "cfddem/core/log.hpp"

namespace cfddem::gas {

namespace {
// Number of multigrid levels the cell grid allows: each coarsening halves every direction with more than
// one cell; stop when a direction becomes odd, smaller than 4 cells, or smaller than its rank count.
Int mg_levels(const grid::Grid& g) {
  PetscInt procs[3];
  CFD_PETSC(DMDAGetInfo(g.pda(), nullptr, nullptr, nullptr, nullptr, &procs[0], &procs[1], &procs[2], nullptr,
                        nullptr, nullptr, nullptr, nullptr, nullptr));
  Int3 n = g.cells();
  Int levels = 1;
  for (;;) {
    bool ok = true, any = false;
    for (int d = 0; d < 3; ++d) {
      if (g.cells()[d] == 1) continue;
      any = true;
      if (n[d] % 2 != 0 || n[d] / 2 < 4 || n[d] / 2 < 2 * procs[d]) ok = false;
    }
    if (!ok || !any) break;
    for (int d = 0; d < 3; ++d)
      if (g.cells()[d] > 1) n[d] /= 2;
    ++levels;
  }
  return levels;
}
}  // namespace

PressureSolver::PressureSolver(const grid::Grid& g, Real rtol, Real atol, bool singular) : g_(g) {
  DM pda = g.pda();
  CFD_PETSC(DMSetMatType(pda, MATAIJ));
  CFD_PETSC(DMCreateMatrix(pda, &A_));
  CFD_PETSC(MatSetOption(A_, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  CFD_PETSC(DMCreateGlobalVector(pda, &b_));
  CFD_PETSC(DMCreateGlobalVector(pda, &x_));
  CFD_PETSC(KSPCreate(g.comm(), &ksp_));
  CFD_PETSC(KSPSetDM(ksp_, pda));
  CFD_PETSC(KSPSetDMActive(ksp_, PETSC_FALSE));
  CFD_PETSC(KSPSetType(ksp_, KSPCG));
  CFD_PETSC(KSPSetTolerances(ksp_, rtol, atol, PETSC_DEFAULT, 1000));
  CFD_PETSC(KSPSetInitialGuessNonzero(ksp_, PETSC_FALSE));
  PC pc;
  CFD_PETSC(KSPGetPC(ksp_, &pc));
  levels_ = mg_levels(g);
  if (levels_ >= 2) {
    CFD_PETSC(PCSetType(pc, PCMG));
    CFD_PETSC(PCMGSetLevels(pc, levels_, nullptr));
    CFD_PETSC(PCMGSetGalerkin(pc, PC_MG_GALERKIN_BOTH));
    // V-cycles: symmetric, as CG needs (full MG took fewer iterations on one rank but is not symmetric
    // and made CG stall on two)
  } else {
    CFD_PETSC(PCSetType(pc, PCGAMG));
  }
  if (singular) {
    CFD_PETSC(MatNullSpaceCreate(g.comm(), PETSC_TRUE, 0, nullptr, &nullspace_));
    CFD_PETSC(MatSetNullSpace(A_, nullspace_));
  }
  CFD_PETSC(KSPSetFromOptions(ksp_));
}

PressureSolver::~PressureSolver() {
  MatNullSpaceDestroy(&nullspace_);
  KSPDestroy(&ksp_);
  VecDestroy(&x_);
  VecDestroy(&b_);
  MatDestroy(&A_);
}

Int PressureSolver::solve(bool reuse_pc) {
  const double t0 = wall_time();
  CFD_PETSC(MatAssemblyBegin(A_, MAT_FINAL_ASSEMBLY));
  CFD_PETSC(MatAssemblyEnd(A_, MAT_FINAL_ASSEMBLY));
  if (nullspace_) CFD_PETSC(MatNullSpaceRemove(nullspace_, b_));
  CFD_PETSC(KSPSetOperators(ksp_, A_, A_));
  CFD_PETSC(KSPSetReusePreconditioner(ksp_, reuse_pc ? PETSC_TRUE : PETSC_FALSE));
  if (nullspace_ && !reuse_pc) {
    // The Galerkin coarse operator is singular too: solve it in the least-squares sense.
    CFD_PETSC(KSPSetUp(ksp_));
    PC pc;
    CFD_PETSC(KSPGetPC(ksp_, &pc));
    PetscBool is_mg;
    CFD_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(pc), PCMG, &is_mg));
    if (is_mg) {
      KSP coarse;
      PC cpc;
      CFD_PETSC(PCMGGetCoarseSolve(pc, &coarse));
      CFD_PETSC(KSPGetPC(coarse, &cpc));
      CFD_PETSC(PCSetType(cpc, PCSVD));
    }
  }
  CFD_PETSC(KSPSolve(ksp_, b_, x_));
  KSPConvergedReason reason;
  CFD_PETSC(KSPGetConvergedReason(ksp_, &reason));
  PetscInt its;
  CFD_PETSC(KSPGetIterationNumber(ksp_, &its));
  if (reason < 0) {
    throw BreakdownError(format("pressure solve diverged after %d iterations (%s); try a smaller time.dt_max "
                                "or other -ksp_type/-pc_type options",
                                static_cast<int>(its), KSPConvergedReasons[reason]));
  }
  last_seconds_ = wall_time() - t0;
  return its;
}

}  // namespace cfddem::gas
