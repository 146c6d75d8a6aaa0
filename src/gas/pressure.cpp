#include "cfddem/gas/pressure.hpp"

#include <algorithm>
#include <vector>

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

// Cell-centred trilinear prolongation from coarse DMDA dc to fine DMDA df (each direction refined by 2 or
// not at all). A fine cell takes 3/4 of its parent and 1/4 of the parent's neighbour on its side, per
// direction; at a non-periodic boundary it takes its parent alone. With restriction P^T and Galerkin coarse
// operators this is h-independent for the cell-centred Laplacian, which Q0 (piecewise constant) is not.
Mat cell_centred_prolongation(DM dc, DM df) {
  PetscInt nc[3], nf[3];
  DMBoundaryType bt[3];
  CFD_PETSC(DMDAGetInfo(dc, nullptr, &nc[0], &nc[1], &nc[2], nullptr, nullptr, nullptr, nullptr, nullptr,
                        nullptr, nullptr, nullptr, nullptr));
  CFD_PETSC(DMDAGetInfo(df, nullptr, &nf[0], &nf[1], &nf[2], nullptr, nullptr, nullptr, nullptr, nullptr, &bt[0],
                        &bt[1], &bt[2], nullptr));
  for (int d = 0; d < 3; ++d)
    if (nf[d] != nc[d] && nf[d] != 2 * nc[d])
      throw Error(format("pressure multigrid: level sizes %d and %d are not a factor 2 apart",
                         static_cast<int>(nf[d]), static_cast<int>(nc[d])));
  const grid::DmdaOwners coarse(dc), fine(df);
  PetscInt xs, ys, zs, xm, ym, zm, ml, mc;
  CFD_PETSC(DMDAGetCorners(df, &xs, &ys, &zs, &xm, &ym, &zm));
  ml = xm * ym * zm;
  {
    PetscInt cx, cy, cz;
    CFD_PETSC(DMDAGetCorners(dc, nullptr, nullptr, nullptr, &cx, &cy, &cz));
    mc = cx * cy * cz;
  }
  Mat P;
  CFD_PETSC(MatCreateAIJ(PetscObjectComm(reinterpret_cast<PetscObject>(df)), ml, mc, PETSC_DETERMINE,
                         PETSC_DETERMINE, 8, nullptr, 8, nullptr, &P));
  // 1-D stencil: up to two coarse indices and weights for fine index i in direction d.
  auto stencil = [&](int d, PetscInt i, PetscInt idx[2], PetscScalar w[2]) -> int {
    if (nf[d] == nc[d]) {
      idx[0] = i;
      w[0] = 1;
      return 1;
    }
    const PetscInt I = i / 2, J = I + (i % 2 == 0 ? -1 : 1);
    idx[0] = I;
    if (J >= 0 && J < nc[d]) {
      idx[1] = J;
    } else if (bt[d] == DM_BOUNDARY_PERIODIC) {
      idx[1] = (J + nc[d]) % nc[d];
    } else {
      w[0] = 1;
      return 1;
    }
    w[0] = 0.75;
    w[1] = 0.25;
    return 2;
  };
  for (PetscInt k = zs; k < zs + zm; ++k)
    for (PetscInt j = ys; j < ys + ym; ++j)
      for (PetscInt i = xs; i < xs + xm; ++i) {
        PetscInt ix[2], iy[2], iz[2];
        PetscScalar wx[2], wy[2], wz[2];
        const int mx = stencil(0, i, ix, wx), my = stencil(1, j, iy, wy), mz = stencil(2, k, iz, wz);
        PetscInt cols[8];
        PetscScalar vals[8];
        int n = 0;
        for (int c = 0; c < mz; ++c)
          for (int b = 0; b < my; ++b)
            for (int a = 0; a < mx; ++a) {
              cols[n] = coarse.global_index({ix[a], iy[b], iz[c]});
              vals[n++] = wx[a] * wy[b] * wz[c];
            }
        const PetscInt row = fine.global_index({i, j, k});
        CFD_PETSC(MatSetValues(P, 1, &row, n, cols, vals, INSERT_VALUES));
      }
  CFD_PETSC(MatAssemblyBegin(P, MAT_FINAL_ASSEMBLY));
  CFD_PETSC(MatAssemblyEnd(P, MAT_FINAL_ASSEMBLY));
  return P;
}
}  // namespace

PressureSolver::PressureSolver(const grid::Grid& g, Real rtol, Real atol, bool singular) : g_(g) {
  DM pda = g.pda();
  CFD_PETSC(DMSetMatType(pda, MATAIJ));
  CFD_PETSC(DMCreateMatrix(pda, &A_));
  CFD_PETSC(MatSetOption(A_, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  // Every rank sets only its own rows (GasSolver::assemble_pressure), so an assembly needs no communication:
  // without this each of the outer iterations' assemblies meets the other ranks (PetscCommBuildTwoSided).
  CFD_PETSC(MatSetOption(A_, MAT_NO_OFF_PROC_ENTRIES, PETSC_TRUE));
  CFD_PETSC(DMCreateGlobalVector(pda, &b_));
  CFD_PETSC(DMCreateGlobalVector(pda, &x_));
  CFD_PETSC(KSPCreate(g.comm(), &ksp_));
  CFD_PETSC(KSPSetType(ksp_, KSPCG));
  CFD_PETSC(KSPSetTolerances(ksp_, rtol, atol, PETSC_DEFAULT, 1000));
  CFD_PETSC(KSPSetInitialGuessNonzero(ksp_, PETSC_FALSE));
  PC pc;
  CFD_PETSC(KSPGetPC(ksp_, &pc));
  int size = 1;
  MPI_Comm_size(g.comm(), &size);
  levels_ = mg_levels(g);
  // A small grid one cell across (a pseudo-2-D bed: 30 x 50, 60 x 150 cells) is cheapest to solve directly:
  // each rank factors the whole operator once per flow step, and CG then converges in one iteration in
  // every outer iteration. Measured with tools/bench (docs/benchmarks.md): at 9,000 cells the step cost
  // 0.58x PCMG's on 2 ranks with LU, at 36,000 cells about the same, and on 3-D grids of 4,000 cells
  // already 2-8x more; hence the limit. The operator is SPD, so Cholesky (nested dissection), which on
  // 60 x 150 cells factors in 0.40-0.57x the time of LU and solves in 0.6-0.9x (docs/parallel.md, "Scaling").
  const Int3& n = g.cells();
  const bool one_across = n[0] == 1 || n[1] == 1 || n[2] == 1;
  direct_ = !singular && one_across && g.global_cells() <= kDirectMaxCells;
  if (direct_) {
    PC factor = pc;
    if (size > 1) {
      CFD_PETSC(PCSetType(pc, PCREDUNDANT));
      KSP inner;
      CFD_PETSC(PCRedundantGetKSP(pc, &inner));
      CFD_PETSC(KSPGetPC(inner, &factor));
    }
    CFD_PETSC(PCSetType(factor, PCCHOLESKY));
    CFD_PETSC(PCFactorSetMatOrderingType(factor, MATORDERINGND));
  } else if (levels_ >= 2) {
    CFD_PETSC(PCSetType(pc, PCMG));
    CFD_PETSC(PCMGSetLevels(pc, levels_, nullptr));
    CFD_PETSC(PCMGSetGalerkin(pc, PC_MG_GALERKIN_BOTH));
    // The hierarchy is algebraic: coarse DMDAs only lay out the cells, the interpolation is ours.
    std::vector<DM> dms(levels_);
    dms[levels_ - 1] = pda;
    for (Int l = levels_ - 1; l > 0; --l) CFD_PETSC(DMCoarsen(dms[l], g.comm(), &dms[l - 1]));
    for (Int l = levels_ - 1; l > 0; --l) {
      Mat P = cell_centred_prolongation(dms[l - 1], dms[l]);
      CFD_PETSC(PCMGSetInterpolation(pc, l, P));
      CFD_PETSC(MatDestroy(&P));
    }
    for (Int l = 0; l < levels_ - 1; ++l) CFD_PETSC(DMDestroy(&dms[l]));
    // Smoother: PETSc's default Chebyshev, preconditioned by Jacobi rather than SOR; measured 2.2x faster
    // per solve at 64^3 and 128^3 with the same iteration count (SOR does not vectorise).
    for (Int l = 1; l < levels_; ++l) {
      KSP smoother;
      PC spc;
      CFD_PETSC(PCMGGetSmoother(pc, l, &smoother));
      CFD_PETSC(KSPGetPC(smoother, &spc));
      CFD_PETSC(PCSetType(spc, PCJACOBI));
    }
    // V-cycles: symmetric, as CG needs (full MG took fewer iterations on one rank but is not symmetric
    // and made CG stall on two)
  } else {
    CFD_PETSC(PCSetType(pc, PCGAMG));
  }
  if (singular) {
    CFD_PETSC(MatNullSpaceCreate(g.comm(), PETSC_TRUE, 0, nullptr, &nullspace_));
    CFD_PETSC(MatSetNullSpace(A_, nullspace_));
  }
  // The Galerkin coarse operators (and GAMG's): PETSc's default parallel PtAP adds the contributions of
  // other ranks in the order their messages arrive, so that with more than one neighbour per rank (a 2 x 2
  // split and up) two runs of a case differ in the last bits, and a restart could not be bitwise. The
  // all-at-once algorithm sums in a fixed order (measured bitwise run to run at 4 and 6 ranks). PETSc takes
  // the choice only from its options database, so solve() puts it there while the preconditioner is set
  // up, unless the user gave -matptap_via (the serial product knows no allatonce: one rank goes without).
  PetscBool user = PETSC_FALSE;
  CFD_PETSC(PetscOptionsHasName(nullptr, nullptr, "-matptap_via", &user));
  ptap_in_order_ = size > 1 && !user;
  CFD_PETSC(KSPSetFromOptions(ksp_));
}

std::string PressureSolver::describe() const {
  PC pc;
  CFD_PETSC(KSPGetPC(ksp_, &pc));
  PCType type;
  CFD_PETSC(PCGetType(pc, &type));
  if (direct_ && (std::string(type) == PCREDUNDANT || std::string(type) == PCCHOLESKY))
    return "direct (Cholesky, nested dissection)";
  if (std::string(type) == PCMG) return format("multigrid, %d levels", static_cast<int>(levels_));
  return type;  // GAMG, or what -pc_type asked for
}

PressureSolver::~PressureSolver() {
  MatNullSpaceDestroy(&nullspace_);
  KSPDestroy(&ksp_);
  VecDestroy(&x_);
  VecDestroy(&b_);
  MatDestroy(&A_);
}

namespace {
// An option in PETSc's database for the lifetime of the object (then gone, so never reported unused).
class ScopedOption {
 public:
  ScopedOption(bool on, const char* name, const char* value) : name_(on ? name : nullptr) {
    if (name_) CFD_PETSC(PetscOptionsSetValue(nullptr, name_, value));
  }
  ~ScopedOption() {
    if (name_) PetscOptionsClearValue(nullptr, name_);
  }
  ScopedOption(const ScopedOption&) = delete;
  ScopedOption& operator=(const ScopedOption&) = delete;

 private:
  const char* name_;
};
}  // namespace

Int PressureSolver::solve(bool reuse_pc) {
  const double t0 = wall_time();
  const ScopedOption ptap(ptap_in_order_ && !reuse_pc, "-matptap_via", "allatonce");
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
