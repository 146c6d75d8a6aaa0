// Monitors: CSV time series of the mass and energy in the domain, pressure differences between planes,
// and plane-average profiles of any field along an axis. All reductions are collective; rank 0 writes.
#pragma once
#include <cstdio>
#include <string>
#include <vector>

#include "cfddem/gas/gas_solver.hpp"

namespace cfddem::diag {

// Sum over the domain of eps rho V [kg]. Collective.
Real gas_mass(gas::GasSolver& gas);
// Sum over the domain of eps rho cp T V [J] (enthalpy relative to 0 K). Collective.
Real gas_energy(gas::GasSolver& gas);
// Average of a cell field over the layer of cells that contains position x along axis. Collective.
Real plane_average(gas::GasSolver& gas, const std::string& field, int axis, Real x);
// Plane averages along axis, one per layer (every rank gets the whole profile). Collective.
std::vector<Real> profile(gas::GasSolver& gas, const std::string& field, int axis);

class Monitors {
 public:
  Monitors(gas::GasSolver& gas, const config::OutputConfig& out);
  ~Monitors();
  // Collective: appends one row to monitors.csv and each profile file.
  void record(Real t, Int step, Real dt);
  std::string path() const { return dir_ + "/monitors.csv"; }

 private:
  gas::GasSolver& gas_;
  config::OutputConfig out_;
  std::string dir_;
  std::FILE* main_ = nullptr;
  std::vector<std::FILE*> prof_;
};

}  // namespace cfddem::diag
