// Where a run's time goes, through PETSc's logging: each phase of a flow step is a PETSc log event
// (class "cfddem"), and the time loop is the log stage "cfddem: time steps", so that `-log_view` lists
// them beside PETSc's own events (KSPSolve, PCSetUp, VecScatter...) with counts, times and the balance
// over ranks. The end-of-run summary reads the same events (seconds()).
//
//   Scope s(Phase::Deposit);   // times the rest of the block as the event "Deposit"
//
// Events nest: a phase's time includes the phases inside it (Gas holds GasMomentum, Pressure and Energy;
// DEM holds DemForces, Halo, Rebuild and Migration).
#pragma once
#include <petsclog.h>

namespace cfddem::profile {

enum class Phase {
  Deposit,      // particle volume, drag and heat coefficients onto the grid
  Gas,          // the whole gas step
  GasMomentum,  // the momentum predictor (assembly and solve)
  Pressure,     // the outer pressure-correction iterations (assembly, KSP, correction)
  Energy,       // the gas energy equation
  Exchange,     // the new gas state to the particles
  DEM,          // all DEM sub-steps of a flow step
  DemForces,    // contact and wall forces
  Halo,         // ghost refresh and displacement check between rebuilds
  Rebuild,      // a whole rebuild: re-sort, migration (its own event too), halo rebuild, neighbour lists
  Migration,    // particles to their new owners
  Output,       // snapshots, checkpoints, monitor and bubble rows
  kCount
};

// Registers the events and the stage and switches PETSc's default logging on if -log_view has not
// (the logging then costs well under a microsecond per event). Idempotent; call after PetscInitialize.
void initialize();
PetscLogEvent event(Phase p);
// The time-loop stage, pushed by Simulation::run.
PetscLogStage time_stage();
// This rank's time in phase p so far, in the time-loop stage [s].
double seconds(Phase p);
// This rank's time and MPI traffic in phase p so far, in the time-loop stage, as PETSc's logging counts it:
// every point-to-point message sent or received (PETSc's own and cfddem's, whose MPI calls PETSc's headers
// wrap for its counters), their bytes, and the reductions.
struct Counts {
  double seconds = 0, messages = 0, bytes = 0, reductions = 0;
  Counts operator-(const Counts& o) const {
    return {seconds - o.seconds, messages - o.messages, bytes - o.bytes, reductions - o.reductions};
  }
};
Counts counts(Phase p);
// The same for a PETSc event by name ("KSPSolve", "PCSetUp"); zero when PETSc has not registered it.
Counts counts(const char* petsc_event);

class Scope {
 public:
  explicit Scope(Phase p) : e_(event(p)) { PetscLogEventBegin(e_, 0, 0, 0, 0); }
  ~Scope() { PetscLogEventEnd(e_, 0, 0, 0, 0); }
  Scope(const Scope&) = delete;
  Scope& operator=(const Scope&) = delete;

 private:
  PetscLogEvent e_;
};

class StageScope {
 public:
  StageScope() { PetscLogStagePush(time_stage()); }
  ~StageScope() { PetscLogStagePop(); }
  StageScope(const StageScope&) = delete;
  StageScope& operator=(const StageScope&) = delete;
};

}  // namespace cfddem::profile
