#include "cfddem/app/simulation.hpp"

#include <cmath>

#include "cfddem/core/log.hpp"

namespace cfddem::app {

Simulation::Simulation(MPI_Comm comm, const config::CaseConfig& cfg, RunOptions opt)
    : comm_(comm), cfg_(cfg), opt_(opt) {
  grid_ = std::make_unique<grid::Grid>(comm, cfg_.domain, cfg_.grid);
  gas_ = std::make_unique<gas::GasSolver>(*grid_, cfg_);
  gas_->initialize();
  if (opt_.write_output) {
    snap_ = std::make_unique<io::SnapshotWriter>(*gas_, cfg_.output.directory);
    mon_ = std::make_unique<diag::Monitors>(*gas_, cfg_.output);
  }
}

Simulation::~Simulation() = default;

RunSummary Simulation::run(Real t_stop) {
  const Real t_end = t_stop > 0 ? std::min(t_stop, cfg_.time.end) : cfg_.time.end;
  const double w0 = wall_time();
  RunSummary sum;
  int size = 1;
  MPI_Comm_size(comm_, &size);
  if (opt_.progress) {
    const Int3& n = grid_->cells();
    log0(comm_, format("cfddem %s: %s\n  grid %d x %d x %d cells (%lld) on %d rank%s, pressure PC levels %d\n",
                       CFDDEM_VERSION, cfg_.title.empty() ? cfg_.file.c_str() : cfg_.title.c_str(),
                       static_cast<int>(n[0]), static_cast<int>(n[1]), static_cast<int>(n[2]),
                       grid_->global_cells(), size, size > 1 ? "s" : "", static_cast<int>(gas_->pressure_levels())));
  }
  const Real out_dt = cfg_.output.interval, mon_dt = cfg_.output.monitor_interval;
  Real next_out = out_dt > 0 ? t_ + out_dt : 1e300;
  Real next_mon = t_;
  if (snap_ && step_ == 0) snap_->write(t_, step_);
  double last_progress = w0;
  const char* last_limit = "";
  Real dt = 0;
  const Real eps_t = 1e-12 * std::max<Real>(1, t_end);
  while (t_ < t_end - eps_t) {
    if (mon_ && t_ >= next_mon - eps_t) {
      mon_->record(t_, step_, dt);
      next_mon = mon_dt > 0 ? next_mon + mon_dt : t_;
    }
    gas::TimeStepLimit lim{cfg_.time.dt, "fixed"};
    if (cfg_.time.dt <= 0) lim = gas_->stable_dt(cfg_.time.cfl, cfg_.time.dt_max);
    dt = lim.dt;
    // land exactly on output times and the end
    if (t_ + dt > t_end) dt = t_end - t_;
    if (snap_ && t_ + dt > next_out) dt = next_out - t_;
    if (dt < cfg_.time.dt_min)
      throw BreakdownError(format("time step %.3e s (%s limit) fell below time.dt_min = %.3e s at step %d, t = %.6e s",
                                  dt, lim.limit, cfg_.time.dt_min, static_cast<int>(step_), t_));
    if (opt_.progress && std::string(lim.limit) != last_limit) {
      log0(comm_, format("  dt = %.4e s (%s limit) from step %d\n", lim.dt, lim.limit, static_cast<int>(step_)));
      last_limit = lim.limit;
    }
    gas::StepInfo info = gas_->step(t_, dt);
    t_ += dt;
    ++step_;
    ++sum.steps;
    sum.ksp_its += info.ksp_its;
    sum.max_mass_residual = std::max(sum.max_mass_residual, info.mass_residual);
    if (snap_ && t_ >= next_out - eps_t) {
      snap_->write(t_, step_);
      next_out += out_dt;
    }
    const double now = wall_time();
    if (opt_.progress && (now - last_progress >= cfg_.output.progress_seconds || t_ >= t_end - eps_t)) {
      const double el = now - w0;
      const double frac = t_ / t_end;
      log0(comm_, format("t = %.5e s  step %d  dt = %.3e s  outer %d  KSP %d  wall %.1f s  left ~%.1f s\n", t_,
                         static_cast<int>(step_), dt, static_cast<int>(info.outer), static_cast<int>(info.ksp_its),
                         el, frac > 0 ? el * (1 - frac) / frac : 0.0));
      last_progress = now;
    }
  }
  if (mon_) mon_->record(t_, step_, dt);
  if (snap_ && out_dt <= 0) snap_->write(t_, step_);
  sum.t = t_;
  sum.wall_seconds = wall_time() - w0;
  if (opt_.progress) {
    log0(comm_, format("done: t = %.6e s in %d steps, %.2f s wall (%.3e s per cell-step); max mass residual %.2e\n",
                       t_, static_cast<int>(sum.steps), sum.wall_seconds,
                       sum.wall_seconds / std::max<double>(1, static_cast<double>(sum.steps) * grid_->global_cells()),
                       sum.max_mass_residual));
    if (snap_) log0(comm_, "  results: " + cfg_.output.directory + "/fields.xdmf (open in ParaView), " +
                               cfg_.output.directory + "/monitors.csv\n");
  }
  return sum;
}

}  // namespace cfddem::app
