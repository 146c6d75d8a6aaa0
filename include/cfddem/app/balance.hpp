// Balance checks of the particle work (docs/parallel.md): at each, the particles and their work on every
// rank as the largest over the mean, a row of balance.csv; with balance.method: metis a new partition of
// the gas cells by work (comm/partition.hpp) when the work is out of balance, taken at the DEM's next
// rebuild. All calls are collective.
#pragma once
#include <cstdio>
#include <string>
#include <vector>

#include "cfddem/comm/decomposition.hpp"
#include "cfddem/config/case.hpp"
#include "cfddem/core/run_state.hpp"
#include "cfddem/dem/dem_solver.hpp"
#include "cfddem/grid/grid.hpp"

namespace cfddem::app {

// The bins of the particle partition: the gas grid's cells.
comm::BinGrid cell_bins(const grid::Grid& grid);

class Balancer {
 public:
  // csv: balance.csv's path ("": no file); resume: the checkpoint's state on a restart.
  Balancer(MPI_Comm comm, const config::CaseConfig& cfg, const grid::Grid& grid, comm::Decomposition& dec,
           dem::DemSolver& dem, const std::string& csv, const RunState* resume);
  ~Balancer();
  Balancer(const Balancer&) = delete;
  Balancer& operator=(const Balancer&) = delete;

  // The bins: the gas grid's cells.
  const comm::BinGrid& bins() const { return bins_; }
  // metis: the first partition, from the particles as they are, renumbered against the gas's boxes; the
  // DEM migrates at once (DemSolver::refresh).
  void initial_partition();
  // A check when t has reached the next check time (then the next one is an interval later).
  void maybe_check(Real t);
  struct Check {
    double particles = 0, work = 0;  // largest rank over the mean
    double predicted = 0;            // the new partition's work, largest over mean (0: none was made)
    bool repartitioned = false;
  };
  Check check(Real t);
  long long repartitions() const { return repartitions_; }
  void save(RunState& s) const;

 private:
  // From this rank's bin sums w, p (work, particles): on rank 0 their sums over the ranks, METIS on them
  // renumbered against the current owners, and that partition's largest work over the mean; the map
  // broadcast to every rank, the figure too (predicted).
  std::vector<int> new_map(const std::vector<double>& w, const std::vector<double>& p, double& predicted) const;
  std::vector<int> current_map() const;  // the current owner of every bin (the boxes': of its centre)

  MPI_Comm comm_;
  const config::BalanceConfig& cfg_;
  comm::Decomposition& dec_;
  dem::DemSolver& dem_;
  comm::BinGrid bins_;
  int rank_ = 0, size_ = 1;
  Real next_ = 0;
  long long repartitions_ = 0;
  std::string csv_path_;
  std::FILE* csv_ = nullptr;
};

}  // namespace cfddem::app
