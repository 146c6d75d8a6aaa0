// Full checkpoints: everything the next flow step reads, so that a run continued from one (--restart)
// goes on as if it had not stopped. One HDF5 file (layout in docs/output.md):
//   /            attributes format ("cfddem checkpoint"), format_version, version (of cfddem), time, step
//   /gas         the gas fields (gas::GasSolver::checkpoint_fields), natural ordering
//   /particles   the particles with their checkpoint attributes and contact history (io/particle_file.hpp)
//   /run         the run's small state (RunState): time, step, dt, next output times, the coupler's and the
//                energy budget's accumulators, the output series' lengths, the resolved case
// It is written under a temporary name, flushed to disk and renamed over the previous one, so that a kill
// at any moment leaves either the old or the new checkpoint complete.
#pragma once
#include <string>

#include "cfddem/core/run_state.hpp"
#include "cfddem/dem/dem_solver.hpp"
#include "cfddem/gas/gas_solver.hpp"

namespace cfddem::io {

inline constexpr int kCheckpointFormat = 1;

// Collective: writes the checkpoint of gas, particles (dem may be null) and state to path.
void write_checkpoint(MPI_Comm comm, const std::string& path, gas::GasSolver& gas, dem::DemSolver* dem,
                      const RunState& state, Real t, Int step);

// Collective: rank 0 checks the file (HDF5, format and its version, the /run entries, the shape of every
// gas dataset for this grid) and every rank gets its /run state. Throws InputError naming the file and
// the dataset, on every rank alike. key names the option or case key the file came from.
RunState read_checkpoint_state(MPI_Comm comm, const std::string& path, const std::string& key, gas::GasSolver& gas);
// Collective: loads the gas fields (after read_checkpoint_state checked them) at time t after step steps.
void read_checkpoint_gas(MPI_Comm comm, const std::string& path, const std::string& key, gas::GasSolver& gas, Real t,
                         Int step);

}  // namespace cfddem::io
