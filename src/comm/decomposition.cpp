#include "cfddem/comm/decomposition.hpp"

#include <algorithm>
#include <limits>

#include "cfddem/core/error.hpp"

namespace cfddem::comm {

Decomposition::Decomposition(MPI_Comm comm, std::array<std::vector<Real>, 3> cuts) : comm_(comm), cuts_(std::move(cuts)) {
  MPI_Comm_rank(comm, &rank_);
  MPI_Comm_size(comm, &size_);
  for (int d = 0; d < 3; ++d) procs_[d] = static_cast<int>(cuts_[d].size()) - 1;
  if (procs_[0] * procs_[1] * procs_[2] != size_) throw Error("Decomposition: box count differs from rank count");
  my_ = {rank_ % procs_[0], (rank_ / procs_[0]) % procs_[1], rank_ / (procs_[0] * procs_[1])};
  for (int d = 0; d < 3; ++d) {
    my_lo_[d] = cuts_[d][my_[d]];
    // the last box along d owns its upper face too: the fast path of owner_of leaves that to the search
    my_hi_[d] = cuts_[d][my_[d] + 1];
  }
}

int Decomposition::owner_of(const Vec3& x) const {
  // Most particles are in this rank's box: no search then (the search below gives the same answer).
  if (x[0] >= my_lo_[0] && x[0] < my_hi_[0] && x[1] >= my_lo_[1] && x[1] < my_hi_[1] && x[2] >= my_lo_[2] &&
      x[2] < my_hi_[2])
    return rank_;
  int r[3];
  for (int d = 0; d < 3; ++d) {
    const auto& c = cuts_[d];
    if (!(x[d] >= c.front() && x[d] <= c.back())) return -1;  // also rejects NaN
    r[d] = static_cast<int>(std::upper_bound(c.begin(), c.end(), x[d]) - c.begin()) - 1;
    r[d] = std::min(r[d], procs_[d] - 1);
  }
  return r[0] + procs_[0] * (r[1] + procs_[1] * r[2]);
}

void Decomposition::ranks_near(const Vec3& x, Real r, std::vector<int>& out) const {
  // Further than r inside this rank's box from all its faces: no other box is near (most particles).
  if (x[0] - r > my_lo_[0] && x[0] + r < my_hi_[0] && x[1] - r > my_lo_[1] && x[1] + r < my_hi_[1] &&
      x[2] - r > my_lo_[2] && x[2] + r < my_hi_[2])
    return;
  int lo[3], hi[3];
  for (int d = 0; d < 3; ++d) {
    const auto& c = cuts_[d];
    // boxes [c[k], c[k+1]] meeting [x - r, x + r]
    lo[d] = std::max(0, static_cast<int>(std::upper_bound(c.begin(), c.end(), x[d] - r) - c.begin()) - 1);
    hi[d] = std::min(procs_[d] - 1, static_cast<int>(std::lower_bound(c.begin(), c.end(), x[d] + r) - c.begin()) - 1);
  }
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i) {
        const int q = i + procs_[0] * (j + procs_[1] * k);
        if (q != rank_) out.push_back(q);
      }
}

Vec3 Decomposition::lo(int rank) const {
  const int i = rank % procs_[0], j = (rank / procs_[0]) % procs_[1], k = rank / (procs_[0] * procs_[1]);
  return {cuts_[0][i], cuts_[1][j], cuts_[2][k]};
}

Vec3 Decomposition::hi(int rank) const {
  const int i = rank % procs_[0], j = (rank / procs_[0]) % procs_[1], k = rank / (procs_[0] * procs_[1]);
  return {cuts_[0][i + 1], cuts_[1][j + 1], cuts_[2][k + 1]};
}

Real Decomposition::min_box_edge() const {
  Real e = std::numeric_limits<Real>::max();
  for (int d = 0; d < 3; ++d)
    for (int k = 0; k < procs_[d]; ++k) e = std::min(e, cuts_[d][k + 1] - cuts_[d][k]);
  return e;
}

}  // namespace cfddem::comm
