// Two-way coupling: exact conservation of particle volume, momentum and heat between the phases, on any
// rank count (the test runs at 1, 2 and 4 ranks).
#include <gtest/gtest.h>

#include "cfddem/core/log.hpp"
#include "helpers.hpp"

using namespace cfddem;

namespace {

// A closed box of air at 300 K with 300 hot (400 K), moving 2 mm glass spheres.
config::CaseConfig hot_box(double dt) {
  return test::make_case(format(R"(
domain: {size: [0.04, 0.04, 0.04]}
grid: {cells: [4, 4, 4]}
initial: {temperature: 300}
time: {end: 1, dt: %g}
particles:
  groups:
    - {diameter: 0.002, density: 2526, heat_capacity: 840, temperature: 400, velocity: [0.3, -0.2, 0.1],
       insert: random, region: {min: [0, 0, 0], max: [0.04, 0.04, 0.04]}, count: 300, seed: 3}
  contact: {k_n: 7000, e_n: 0.9, beta_0: 0.33, mu_f: 0.1}
coupling: {drag: gidaspow, heat: gunn}
)", dt));
}

}  // namespace

TEST(Coupling, VolumeMomentumAndHeatAreExchangedExactly) {
  const double dt = 1e-4;
  auto cfg = hot_box(dt);
  app::Simulation sim(PETSC_COMM_WORLD, cfg, test::quiet());
  ASSERT_NE(sim.coupler(), nullptr);
  const grid::Grid& g = sim.gas().grid();
  // particle volume = the solids volume of the grid, to round-off
  const auto& p = sim.dem()->particles();
  double vp = 0;
  for (size_t i = 0; i < p.n_owned(); ++i) vp += particles::sphere_volume(p.d[i]);
  MPI_Allreduce(MPI_IN_PLACE, &vp, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  const std::vector<double> eps = test::gather(g, sim.gas().eps());
  double vs = 0;
  for (double e : eps) vs += (1 - e) * g.cell_volume();
  MPI_Bcast(&vs, 1, MPI_DOUBLE, 0, PETSC_COMM_WORLD);
  EXPECT_NEAR(vs, vp, 1e-13 * vp);
  EXPECT_NEAR(vp, 300 * particles::sphere_volume(0.002), 1e-13 * vp);
  // one flow step: what the particles receive, the gas loses
  sim.run(dt);
  const auto& tot = sim.coupler()->totals();
  const Vec3 gas_loss = sim.coupler()->gas_momentum_loss(dt);
  const double scale = 300 * particles::sphere_mass(2526, 0.002) * 0.3;  // momentum of the particles
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(std::abs(tot.drag_impulse[c]), 1e-6 * scale) << c;  // the exchange is not trivially zero
    EXPECT_NEAR(tot.drag_impulse[c], gas_loss[c], 1e-12 * scale) << c;
  }
  const double heat_gas = sim.coupler()->gas_heat_loss(dt);
  EXPECT_LT(tot.heat, 0);  // hot particles give heat to the gas
  EXPECT_NEAR(tot.heat, heat_gas, 1e-12 * std::abs(tot.heat));
}
