// Two-way coupling: exact conservation of particle volume, momentum and heat between the phases, on any
// rank count (the test runs at 1, 2 and 4 ranks).
#include <gtest/gtest.h>

#include "cfddem/core/log.hpp"
#include "dem_helpers.hpp"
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

namespace {

struct Settled {
  Vec3 v;            // particle velocity at the end
  double mu, rho_g;  // the gas's viscosity and density
};

// One glass sphere of 100 um released at rest in a closed box of still air; its velocity after t_end at
// flow step dt. The cells are 200 d, so that the particle's own wake is spread thin (the unresolved
// model's regime), and it falls far from the walls.
Settled settle(double dt, double t_end, const char* drag) {
  auto cfg = test::make_case(format(R"(
domain: {size: [0.1, 0.1, 0.4]}
grid: {cells: [5, 5, 20]}
gas: {energy: false}
time: {end: %g, dt: %g}
particles:
  groups:
    - {diameter: 1e-4, density: 2500, insert: random, count: 1, seed: 1,
       region: {min: [0.0499, 0.0499, 0.3499], max: [0.0501, 0.0501, 0.3501]}}
  contact: {collision_time: 0.01}
coupling: {drag: %s}
)", t_end, dt, drag));
  app::Simulation sim(PETSC_COMM_WORLD, cfg, test::quiet());
  sim.run();
  const auto& pr = sim.gas().props();
  return {test::find(*sim.dem(), 0, PETSC_COMM_WORLD).v, pr.mu(300), pr.density(cfg.initial.pressure, 300)};
}

// Schiller-Naumann terminal velocity, (rho_p - rho_g) V g = 3 pi mu d v (1 + 0.15 Re^0.687), by bisection.
double schiller_naumann(double d, double rho_p, double rho_g, double mu, double g) {
  const double w = (rho_p - rho_g) * M_PI * d * d * d / 6 * g;
  double lo = 0, hi = 100;
  for (int it = 0; it < 200; ++it) {
    const double v = 0.5 * (lo + hi), re = rho_g * v * d / mu;
    (3 * M_PI * mu * d * v * (1 + 0.15 * std::pow(re, 0.687)) > w ? hi : lo) = v;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

// The terminal velocity of a single particle is Schiller-Naumann's within 2 %, with the Wen-Yu and
// Gidaspow laws (both reduce to it for an isolated particle), at a flow step of about a fiftieth of the
// particle's relaxation time and at one of twice it: the drag's exact relaxation (coupler.hpp) lets small
// particles run at large flow steps without changing their terminal slip.
TEST(Coupling, SingleParticleSettlesAtSchillerNaumannVelocity) {
  for (const char* drag : {"wen_yu", "gidaspow"})
    for (double dt : {1e-3, 0.1}) {
      const Settled s = settle(dt, 0.6, drag);
      const double vt = schiller_naumann(1e-4, 2500, s.rho_g, s.mu, 9.81);
      if (test::rank_of(PETSC_COMM_WORLD) == 0)
        std::printf("  %s, dt %.0e s: v_z = %.5f m/s, Schiller-Naumann %.5f m/s (%+.3f %%), |v_x|+|v_y| %.1e\n", drag, dt,
                    s.v[2], -vt, 100 * (-s.v[2] / vt - 1), std::abs(s.v[0]) + std::abs(s.v[1]));
      EXPECT_NEAR(-s.v[2] / vt, 1.0, 0.02) << drag << " dt " << dt;
      EXPECT_LT(std::abs(s.v[0]) + std::abs(s.v[1]), 1e-3 * vt);
    }
}
