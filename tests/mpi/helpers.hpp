// Helpers for the verification tests: run a case given as YAML text and gather fields on rank 0.
#pragma once
#include <petscdmda.h>

#include <string>
#include <vector>

#include "cfddem/app/simulation.hpp"

namespace cfddem::test {

inline config::CaseConfig make_case(const std::string& yaml) { return config::parse_case(yaml, "test.yaml"); }

// A cell field of the simulation in natural ordering, gathered on rank 0 (empty elsewhere). Collective.
inline std::vector<double> gather(const grid::Grid& g, grid::Field& f) {
  f.local_to_global(g.da());
  Vec nat, all;
  DMDACreateNaturalVector(g.da(), &nat);
  DMDAGlobalToNaturalBegin(g.da(), f.g, INSERT_VALUES, nat);
  DMDAGlobalToNaturalEnd(g.da(), f.g, INSERT_VALUES, nat);
  VecScatter sc;
  VecScatterCreateToZero(nat, &sc, &all);
  VecScatterBegin(sc, nat, all, INSERT_VALUES, SCATTER_FORWARD);
  VecScatterEnd(sc, nat, all, INSERT_VALUES, SCATTER_FORWARD);
  PetscInt n;
  VecGetLocalSize(all, &n);
  const PetscScalar* a;
  VecGetArrayRead(all, &a);
  std::vector<double> out(a, a + n);
  VecRestoreArrayRead(all, &a);
  VecScatterDestroy(&sc);
  VecDestroy(&all);
  VecDestroy(&nat);
  return out;
}

inline int rank_of(MPI_Comm c) {
  int r = 0;
  MPI_Comm_rank(c, &r);
  return r;
}

inline app::RunOptions quiet() { return app::RunOptions{false, false, ""}; }

}  // namespace cfddem::test
