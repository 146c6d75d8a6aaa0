// Particles in HDF5 (group /particles), shared by snapshots and checkpoints: one dataset per attribute of
// particles::ParticleStore::visit() with the flag kSnapshot (kCheckpoint in checkpoints), (N) or (N, 3):
//   id, position, velocity, omega, diameter, mass [, temperature, heat_capacity]
//   build_position [, gas_force, other_impulse]            -- checkpoints only (the last two: coupled runs)
//   contact_count (N) and contacts (M, 4): partner id, tangential spring (x, y, z)   -- checkpoints only
// Rows are the owned particles of all ranks, rank after rank. Any such file can start a run
// (particles.file): a settled bed written by an earlier run, or a checkpoint, which also restores the
// contact history, so the run continues as if it had not stopped.
#pragma once
#include <petscviewer.h>

#include <string>
#include <vector>

#include "cfddem/dem/dem_solver.hpp"

namespace cfddem::io {

// Collective: writes the particles into the open HDF5 viewer; checkpoint adds the attributes that only
// checkpoints hold and the contact history. Returns the global count.
long long write_particles(PetscViewer v, MPI_Comm comm, const dem::DemSolver& dem, bool checkpoint);
// Collective: a checkpoint file (particles with contact history, attributes time and step), written under a
// temporary name and renamed into place. Refreshes the DEM's lists first (DemSolver::refresh).
void write_particle_checkpoint(MPI_Comm comm, const std::string& path, dem::DemSolver& dem, Real t, Int step);
// Collective: reads a particle file written by either of the above; each rank takes an equal share of the
// rows as owned particles (DemSolver::setup() sends them to their owners) with their contact history when
// the file has one. restart: the checkpoint-only attributes are required (otherwise read when present).
// rank_rows: how many rows each rank takes, in rank order (a checkpoint's own split), instead of equal shares.
// Throws InputError naming the file (and key) when it cannot be read. Returns the count.
long long read_particles(MPI_Comm comm, const std::string& path, const std::string& key, dem::DemSolver& dem,
                         bool restart = false, const std::vector<long long>* rank_rows = nullptr);

}  // namespace cfddem::io
