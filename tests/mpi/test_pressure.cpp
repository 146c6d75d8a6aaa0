// The pressure solver alone: a cell-centred Poisson problem with a manufactured solution. Checks the
// discretisation's order and that the multigrid preconditioner's iteration count does not grow with the
// grid (the property that keeps the pressure solve O(N)). Runs at 1, 2 and 4 ranks.
#include <gtest/gtest.h>

#include <cmath>

#include "cfddem/gas/pressure.hpp"
#include "helpers.hpp"

using namespace cfddem;

namespace {

struct PoissonResult {
  double max_error;
  int iterations;
};

// -lap p = 3 pi^2 p on the unit cube with p = sin(pi x) cos(pi y) cos(pi z): p = 0 on the x faces
// (like an outlet), zero normal gradient on the others (like walls). Finite volumes, 7-point stencil.
PoissonResult solve_poisson(int n) {
  config::DomainConfig dom{{0, 0, 0}, {1, 1, 1}};
  config::GridConfig gc{{n, n, n}, {false, false, false}};
  grid::Grid g(PETSC_COMM_WORLD, dom, gc);
  gas::PressureSolver ps(g, 1e-10, 0, false);
  const double h = 1.0 / n, pi = M_PI;
  auto exact = [&](int i, int j, int k) {
    return std::sin(pi * g.centre(0, i)) * std::cos(pi * g.centre(1, j)) * std::cos(pi * g.centre(2, k));
  };
  const auto box = g.owned();
  PetscScalar*** b;
  CFD_PETSC(DMDAVecGetArray(g.pda(), ps.rhs(), &b));
  for (Int k = box.lo[2]; k < box.hi[2]; ++k)
    for (Int j = box.lo[1]; j < box.hi[1]; ++j)
      for (Int i = box.lo[0]; i < box.hi[0]; ++i) {
        MatStencil row{k, j, i, 0}, cols[7];
        PetscScalar vals[7];
        int nc = 1;
        double diag = 0;
        const Int c[3] = {i, j, k};
        for (int d = 0; d < 3; ++d)
          for (int s = -1; s <= 1; s += 2) {
            const Int m = c[d] + s;
            if (m < 0 || m >= n) {
              if (d == 0) diag += 2 * h;  // Dirichlet face: A / (h/2) with A = h^2
              continue;
            }
            MatStencil col = row;
            (d == 0 ? col.i : d == 1 ? col.j : col.k) = m;
            cols[nc] = col;
            vals[nc++] = -h;
            diag += h;
          }
        cols[0] = row;
        vals[0] = diag;
        CFD_PETSC(MatSetValuesStencil(ps.matrix(), 1, &row, nc, cols, vals, INSERT_VALUES));
        b[k][j][i] = h * h * h * 3 * pi * pi * exact(i, j, k);
      }
  CFD_PETSC(DMDAVecRestoreArray(g.pda(), ps.rhs(), &b));
  const int its = ps.solve();
  const PetscScalar*** x;
  CFD_PETSC(DMDAVecGetArrayRead(g.pda(), ps.solution(), &x));
  double err = 0;
  for (Int k = box.lo[2]; k < box.hi[2]; ++k)
    for (Int j = box.lo[1]; j < box.hi[1]; ++j)
      for (Int i = box.lo[0]; i < box.hi[0]; ++i) err = std::max(err, std::abs(x[k][j][i] - exact(i, j, k)));
  CFD_PETSC(DMDAVecRestoreArrayRead(g.pda(), ps.solution(), &x));
  double gerr;
  MPI_Allreduce(&err, &gerr, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD);
  return {gerr, its};
}

}  // namespace

TEST(PressureSolver, PoissonSecondOrderAndGridIndependentIterations) {
  const int n[3] = {16, 32, 64};
  PoissonResult r[3];
  for (int i = 0; i < 3; ++i) r[i] = solve_poisson(n[i]);
  const double order = std::log(r[1].max_error / r[2].max_error) / std::log(2.0);
  if (test::rank_of(PETSC_COMM_WORLD) == 0)
    std::printf("  Poisson: max error %.3e (16^3), %.3e (32^3), %.3e (64^3), order %.2f; CG+MG its %d, %d, %d\n",
                r[0].max_error, r[1].max_error, r[2].max_error, order, r[0].iterations, r[1].iterations,
                r[2].iterations);
  EXPECT_GT(order, 1.9);
  EXPECT_LT(order, 2.1);
  // Multigrid: the count to a 1e-10 reduction stays flat from 16^3 to 64^3 (Q0 prolongation grew by half).
  EXPECT_LE(r[2].iterations, r[0].iterations + 2);
  EXPECT_LE(r[2].iterations, 12);
}
