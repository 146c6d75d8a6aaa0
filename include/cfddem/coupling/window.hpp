// The grid points around a rank's particles when the particles do not live in the gas's rank boxes
// (balance.method: metis, docs/parallel.md): a box of cells, and one of faces, around the rank's part of
// the particle partition plus the coupling's reach (grid::Grid::kCoupledGhosts cells), inside the domain.
// Gas fields come into it from their DMDA owners and the particles' deposits go out of it, summed onto the
// owners, through PETSc's star forests (PetscSF): neighbour messages only, no global array.
#pragma once
#include <petscsf.h>

#include <cstddef>

#include "cfddem/grid/grid.hpp"

namespace cfddem::coupling {

// Flat indexing of a box of grid points: (i, j, k) at (k - k0) sz + (j - j0) sy + (i - i0).
struct Layout {
  Int3 lo{0, 0, 0};
  std::ptrdiff_t sy = 0, sz = 0;
  std::ptrdiff_t at(Int i, Int j, Int k) const { return (k - lo[2]) * sz + (j - lo[1]) * sy + (i - lo[0]); }
  std::ptrdiff_t stride(int d) const { return d == 0 ? 1 : d == 1 ? sy : sz; }
};

class GridWindow {
 public:
  // Collective. lo, hi: the box of this rank's cells of the partition.
  GridWindow(const grid::Grid& g, const Vec3& lo, const Vec3& hi);
  ~GridWindow();
  GridWindow(const GridWindow&) = delete;
  GridWindow& operator=(const GridWindow&) = delete;

  const Layout& cells() const { return cells_; }
  const Layout& faces() const { return faces_; }
  size_t cell_count() const { return ncell_; }
  // the faces' box [lo, hi) in face indices (the cells' reaches one layer further on every side)
  const Int3& face_lo() const { return faces_.lo; }
  const Int3& face_hi() const { return fhi_; }
  size_t face_count() const { return nface_; }
  // Collective: the window's values (dof a point, dof <= 6) of a global vector of the cell DMDA (da or one
  // compatible with it) or of the face DMDA (fda or compatible).
  void fill_cells(Vec global, int dof, PetscScalar* out) const { move(cell_sf_, global, dof, out, false); }
  void fill_faces(Vec global, int dof, PetscScalar* out) const { move(face_sf_, global, dof, out, false); }
  // Collective: the window's values added onto their owners' entries of the global vector.
  void add_cells(PetscScalar* in, int dof, Vec global) const { move(cell_sf_, global, dof, in, true); }
  void add_faces(PetscScalar* in, int dof, Vec global) const { move(face_sf_, global, dof, in, true); }

 private:
  void move(PetscSF sf, Vec global, int dof, PetscScalar* window, bool add) const;
  Layout cells_, faces_;
  Int3 fhi_{};
  size_t ncell_ = 0, nface_ = 0;
  PetscSF cell_sf_ = nullptr, face_sf_ = nullptr;
  MPI_Datatype unit_[7]{};  // dof contiguous scalars
};

}  // namespace cfddem::coupling
