// Which rank owns a point, and which ranks' domains come near it. Today the domains are the DMDA's rank
// boxes (given as the cut planes of each direction); a particle-weighted partition will replace this class
// and nothing else. Not collective: every rank holds the same description.
#pragma once
#include <mpi.h>

#include <array>
#include <vector>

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
  // The lower and upper corners of a rank's box; the domain is box of all.
  Vec3 lo(int rank) const;
  Vec3 hi(int rank) const;
  Vec3 domain_lo() const { return {cuts_[0].front(), cuts_[1].front(), cuts_[2].front()}; }
  Vec3 domain_hi() const { return {cuts_[0].back(), cuts_[1].back(), cuts_[2].back()}; }
  // Smallest box edge over all ranks and directions (the halo must not be wider).
  Real min_box_edge() const;

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  std::array<std::vector<Real>, 3> cuts_;
  std::array<int, 3> procs_{};
  std::array<int, 3> my_{};  // this rank's box index per direction
  Vec3 my_lo_{}, my_hi_{};   // this rank's box
};

}  // namespace cfddem::comm
