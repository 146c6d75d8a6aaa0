// Snapshots: one parallel HDF5 file per output time (through PETSc's HDF5 viewer, natural ordering) and
// one XDMF file listing them all, which ParaView opens as a time series. Each file is written under a
// temporary name and renamed into place, so a crash never leaves a corrupt file in place of a good one.
// The layout is documented in docs/output.md.
#pragma once
#include <string>
#include <vector>

#include "cfddem/core/run_state.hpp"
#include "cfddem/dem/dem_solver.hpp"
#include "cfddem/gas/gas_solver.hpp"

namespace cfddem::io {

class SnapshotWriter {
 public:
  // Collective. Creates the directory. With dem, each snapshot also holds the particles (group
  // /particles); fields.xdmf shows them beside the gas at each time, and particles.xdmf alone.
  SnapshotWriter(gas::GasSolver& gas, const std::string& directory, const dem::DemSolver* dem = nullptr);
  ~SnapshotWriter();
  // Collective: writes fields_<index>.h5 and rewrites fields.xdmf.
  void write(Real t, Int step);
  const std::string& xdmf_path() const { return xdmf_; }
  // The series so far (times and particle counts), for a checkpoint; load() takes it back on restart and
  // rewrites the XDMF files, so that they name the snapshots up to the checkpoint (collective).
  void save(RunState& state) const;
  void load(const RunState& state);
  const std::vector<std::string>& files() const { return files_; }

 private:
  void write_xdmf() const;
  void write_particles(PetscViewer v);
  void write_particles_xdmf() const;
  std::string particle_grid(size_t s, bool with_time) const;
  gas::GasSolver& gas_;
  const dem::DemSolver* dem_;
  std::vector<long long> counts_;  // particles in each snapshot
  std::string dir_, xdmf_;
  std::vector<std::string> files_;
  std::vector<Real> times_;
  Vec vel_ = nullptr;
};

// Rank 0 renames tmp to final after everyone has finished writing (collective).
void commit_file(MPI_Comm comm, const std::string& tmp, const std::string& final_path);
// Creates a directory (and parents) on rank 0 and waits for it (collective). Throws on failure.
void make_directory(MPI_Comm comm, const std::string& dir);

}  // namespace cfddem::io
