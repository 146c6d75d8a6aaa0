// Which rank owns a point, and which ranks' domains come near it. The domains are either the DMDA's rank
// boxes (given as the cut planes of each direction) or a partition of bins (comm/partition.hpp: METIS on
// the particle work), each bin a rank's. Not collective: every rank holds the same description.
#pragma once
#include <mpi.h>

#include <array>
#include <vector>

#include "cfddem/comm/partition.hpp"
#include "cfddem/core/types.hpp"

namespace cfddem::comm {

class Decomposition {
 public:
  // cuts[d] holds procs[d] + 1 increasing coordinates; rank numbering x fastest (as DMDA).
  Decomposition(MPI_Comm comm, std::array<std::vector<Real>, 3> cuts);
  MPI_Comm comm() const { return comm_; }
  int rank() const { return rank_; }
  int size() const { return size_; }
  // The rank whose box holds x, or -1 when x is outside the domain.
  int owner_of(const Vec3& x) const;
  // Ranks other than this one whose box comes within distance r (per direction) of x. Appends to out.
  void ranks_near(const Vec3& x, Real r, std::vector<int>& out) const;
  // The lower and upper corners of a rank's box (with bins: the box around its bins); the domain is box of all.
  Vec3 lo(int rank) const;
  Vec3 hi(int rank) const;
  // From now on a point belongs to the rank of its bin: owner[b] for bin b of `bins` (every rank must give
  // the same map; bins over the whole domain). The particles then migrate at the caller's next migration.
  void use_bins(const BinGrid& bins, std::vector<int> owner);
  // The same, at the DEM's next rebuild (DemSolver calls apply_staged() there), so that a repartition costs
  // no rebuild of its own and leaves the run's rebuilds, and with them its answers, as they were.
  void stage_bins(const BinGrid& bins, std::vector<int> owner);
  bool apply_staged();  // true when a staged map took effect
  bool has_staged() const { return !staged_.empty(); }
  const std::vector<int>& staged_owner() const { return staged_; }
  bool by_bins() const { return !owner_.empty(); }
  const BinGrid& bins() const { return bins_; }
  const std::vector<int>& bin_owner() const { return owner_; }
  // Counts the changes of the ranks' domains (use_bins), for what is built on them (the coupling's windows).
  long long epoch() const { return epoch_; }
  Vec3 domain_lo() const { return {cuts_[0].front(), cuts_[1].front(), cuts_[2].front()}; }
  Vec3 domain_hi() const { return {cuts_[0].back(), cuts_[1].back(), cuts_[2].back()}; }
  // Smallest box edge over all ranks and directions (the halo must not be wider).
  Real min_box_edge() const;

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  long long epoch_ = 0;
  std::array<std::vector<Real>, 3> cuts_;
  std::array<int, 3> procs_{};
  std::array<int, 3> my_{};  // this rank's box index per direction
  Vec3 my_lo_{}, my_hi_{};   // this rank's box (with bins: around its bins)
  // the partition by bins (empty owner_: the boxes of cuts_)
  BinGrid bins_;
  std::vector<int> owner_;
  BinGrid staged_bins_;
  std::vector<int> staged_;
  // ranks_near's fast answer: bins whose neighbourhood of reach_ cells all belongs to this rank
  mutable Real reach_ = -1;
  mutable std::vector<char> inner_;
  void update_inner(Real r) const;
};

}  // namespace cfddem::comm
