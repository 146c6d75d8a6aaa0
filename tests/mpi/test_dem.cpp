// DEM verification against closed forms (formulas.md "Soft-sphere contact"); every test runs at 1, 2
// and 4 ranks, with the collisions placed on the boundary between rank boxes.
#include <gtest/gtest.h>

#include <cmath>

#include "cfddem/core/log.hpp"
#include "dem_helpers.hpp"
#include "helpers.hpp"

using namespace cfddem;

namespace {

const double kD = 0.002, kRho = 2526;
const double kMass = kRho * M_PI * kD * kD * kD / 6;

struct Impact {
  double e;      // measured restitution
  double t_c;    // measured contact duration [s]
};

// Head-on impact at relative speed 1 m/s, dt = t_c/50, no gravity; the contact's start and end are found
// by linear interpolation of the gap between steps. wall: one particle against x_min; else two
// particles meeting on the plane x = L/2 (the rank boundary when the grid is split in x).
Impact head_on(bool wall) {
  auto par = test::glass_params(0.97, 0.33, 0.1, {0, 0, 0});
  const double L = 0.04;
  auto W = test::make_dem(PETSC_COMM_WORLD, {L, 0.01, 0.01}, {8, 2, 2}, par);
  auto& dem = *W.dem;
  const double gap0 = 0.2 * kD;
  if (test::rank_of(PETSC_COMM_WORLD) == 0) {
    if (wall) {
      dem.particles().add_owned(0, {0.5 * kD + gap0, 0.005, 0.005}, {-1, 0, 0}, kD, kRho);
    } else {
      dem.particles().add_owned(0, {0.5 * L - 0.5 * kD - gap0 / 2, 0.005, 0.005}, {0.5, 0, 0}, kD, kRho);
      dem.particles().add_owned(1, {0.5 * L + 0.5 * kD + gap0 / 2, 0.005, 0.005}, {-0.5, 0, 0}, kD, kRho);
    }
  }
  dem.setup();
  const double tc = dem.collision_time();
  const double tc_expected = par.law.t_c(wall ? kMass : kMass / 2);
  EXPECT_NEAR(tc, std::min(tc_expected, par.law.t_c(kMass / 2)), 1e-15);
  const double dt = tc_expected / 50;
  auto gap = [&] {
    auto a = test::find(dem, 0, PETSC_COMM_WORLD);
    if (wall) return a.x[0] - 0.5 * kD;
    auto b = test::find(dem, 1, PETSC_COMM_WORLD);
    return b.x[0] - a.x[0] - kD;
  };
  double t = 0, g_prev = gap(), t_in = -1, t_out = -1;
  for (int s = 0; s < 2000 && t_out < 0; ++s) {
    dem.step(dt);
    t += dt;
    const double g = gap();
    if (t_in < 0 && g < 0) t_in = t - dt * g / (g - g_prev);
    if (t_in >= 0 && g >= 0) t_out = t - dt * g / (g - g_prev);
    g_prev = g;
  }
  for (int s = 0; s < 5; ++s) dem.step(dt);
  auto a = test::find(dem, 0, PETSC_COMM_WORLD);
  double e;
  if (wall) {
    e = a.v[0] / 1.0;
  } else {
    auto b = test::find(dem, 1, PETSC_COMM_WORLD);
    e = (b.v[0] - a.v[0]) / 1.0;
  }
  return {e, t_out - t_in};
}

}  // namespace

TEST(Dem, HeadOnParticleParticleRestitutionAndContactTime) {
  const Impact r = head_on(false);
  const double tc = dem::ContactLaw::make(7000, 0.97, 0.33, 0.1).t_c(kMass / 2);
  if (test::rank_of(PETSC_COMM_WORLD) == 0)
    std::printf("  particle-particle: e_n %.5f (0.97), contact %.4e s (t_c %.4e s)\n", r.e, r.t_c, tc);
  EXPECT_NEAR(r.e, 0.97, 0.005 * 0.97);
  EXPECT_NEAR(r.t_c, tc, 0.01 * tc);
}

TEST(Dem, HeadOnParticleWallRestitutionAndContactTime) {
  const Impact r = head_on(true);
  const double tc = dem::ContactLaw::make(7000, 0.97, 0.33, 0.1).t_c(kMass);
  if (test::rank_of(PETSC_COMM_WORLD) == 0)
    std::printf("  particle-wall: e_n %.5f (0.97), contact %.4e s (t_c %.4e s)\n", r.e, r.t_c, tc);
  EXPECT_NEAR(r.e, 0.97, 0.005 * 0.97);
  EXPECT_NEAR(r.t_c, tc, 0.01 * tc);
}

namespace {

// A sphere without spin hits the floor with normal speed 1 m/s and tangential speed vt (along x).
// Returns the rebound (tangential velocity, R * omega_y).
std::pair<double, double> oblique(double vt, double beta0, double mu) {
  auto par = test::glass_params(0.97, beta0, mu, {0, 0, 0});
  auto W = test::make_dem(PETSC_COMM_WORLD, {0.2, 0.01, 0.02}, {8, 2, 2}, par);
  auto& dem = *W.dem;
  const double tc = par.law.t_c(kMass);
  const double dt = tc / 50;
  // start so that the contact happens in the middle of the box, on the x rank boundary
  const double x0 = 0.1 - vt * (0.1 * kD);
  if (test::rank_of(PETSC_COMM_WORLD) == 0) dem.particles().add_owned(0, {x0, 0.005, 0.5 * kD + 0.1 * kD}, {vt, 0, -1}, kD, kRho);
  dem.setup();
  for (int s = 0; s < 200; ++s) dem.step(dt);
  auto a = test::find(dem, 0, PETSC_COMM_WORLD);
  EXPECT_GT(a.v[2], 0.9);  // it did bounce
  return {a.v[0], 0.5 * kD * a.w[1]};
}

}  // namespace

TEST(Dem, ObliqueImpactsStickingAndSlidingAgainstImpulseSolution) {
  const double e = 0.97, b0 = 0.33;
  double worst = 0;
  for (double vt : {0.2, 0.5, 1.0, 2.0}) {
    // sticking (mu_f large): the contact point's tangential velocity is reversed and scaled by beta_0
    auto [v, rw] = oblique(vt, b0, 10);
    const double v_ex = vt * (1 - 2.0 / 7.0 * (1 + b0)), rw_ex = vt * 5.0 / 7.0 * (1 + b0);
    worst = std::max({worst, std::abs(v - v_ex) / vt, std::abs(rw - rw_ex) / vt});
    if (test::rank_of(PETSC_COMM_WORLD) == 0) std::printf("    sticking vt/vn %.1f: v_t' %.5f (%.5f), R w' %.5f (%.5f)\n", vt, v, v_ex, rw, rw_ex);
    EXPECT_NEAR(v, v_ex, 0.01 * vt) << "sticking, vt/vn = " << vt;
    EXPECT_NEAR(rw, rw_ex, 0.01 * vt) << "sticking, vt/vn = " << vt;
  }
  double worst_s = 0;
  for (double vt : {1.0, 2.0, 4.0}) {
    // sliding throughout (vt/vn > 3.5 mu (1+e)/(1+b0) = 0.52): the tangential impulse is mu_f times the normal one
    const double mu = 0.1;
    auto [v, rw] = oblique(vt, b0, mu);
    const double J = mu * (1 + e);
    const double v_ex = vt - J, rw_ex = 2.5 * J;
    worst_s = std::max({worst_s, std::abs(v - v_ex) / J, std::abs(rw - rw_ex) / rw_ex});
    EXPECT_NEAR(v, v_ex, 0.02 * J) << "sliding, vt/vn = " << vt;
    EXPECT_NEAR(rw, rw_ex, 0.02 * rw_ex) << "sliding, vt/vn = " << vt;
  }
  if (test::rank_of(PETSC_COMM_WORLD) == 0)
    std::printf("  oblique impacts: sticking max error %.2e of v_t, sliding max error %.2e of the impulse\n", worst, worst_s);
}

TEST(Dem, FreeFallMatchesClosedForm) {
  auto par = test::glass_params(0.97, 0.33, 0.1, {0, 0, -9.81});
  auto W = test::make_dem(PETSC_COMM_WORLD, {0.02, 0.02, 0.2}, {2, 2, 8}, par);
  auto& dem = *W.dem;
  const double z0 = 0.19, v0 = 0.3;
  if (test::rank_of(PETSC_COMM_WORLD) == 0) dem.particles().add_owned(7, {0.01, 0.01, z0}, {0, 0, v0}, kD, kRho);
  dem.setup();
  const double dt = 1e-5;
  const int n = 15000;  // 0.15 s, crossing the z rank boundaries
  for (int s = 0; s < n; ++s) dem.step(dt);
  const double t = n * dt;
  auto a = test::find(dem, 7, PETSC_COMM_WORLD);
  const double z_ex = z0 + v0 * t - 0.5 * 9.81 * t * t, v_ex = v0 - 9.81 * t;
  // symplectic Euler: v exact, z lags the closed form by g t dt / 2
  EXPECT_NEAR(a.v[2], v_ex, 1e-12);
  EXPECT_NEAR(a.x[2], z_ex - 0.5 * 9.81 * t * dt, 1e-12);
  EXPECT_LT(std::abs(a.x[2] - z_ex), 1e-3 * std::abs(z_ex - z0));
}

TEST(Dem, RestingParticleAndColumnReachStaticOverlaps) {
  auto par = test::glass_params(0.3, 0.33, 0.5, {0, 0, -9.81});
  const int N = 5;
  auto W = test::make_dem(PETSC_COMM_WORLD, {0.01, 0.01, 0.04}, {2, 2, 8}, par);
  auto& dem = *W.dem;
  // a single particle at x = 0.0025 and a column of N at x = 0.0075, all just touching
  if (test::rank_of(PETSC_COMM_WORLD) == 0) {
    dem.particles().add_owned(100, {0.0025, 0.005, 0.5 * kD}, {0, 0, 0}, kD, kRho);
    for (int k = 0; k < N; ++k) dem.particles().add_owned(k, {0.0075, 0.005, 0.5 * kD + k * kD}, {0, 0, 0}, kD, kRho);
  }
  dem.setup();
  const double dt = dem.collision_time() / 50;
  for (int s = 0; s < 20000; ++s) dem.step(dt);
  const double d1 = kMass * 9.81 / 7000;  // overlap under one particle's weight
  auto single = test::find(dem, 100, PETSC_COMM_WORLD);
  EXPECT_NEAR(0.5 * kD - single.x[2], d1, 1e-4 * d1);
  std::vector<double> z(N);
  for (int k = 0; k < N; ++k) z[k] = test::find(dem, k, PETSC_COMM_WORLD).x[2];
  EXPECT_NEAR(0.5 * kD - z[0], N * d1, 1e-4 * N * d1);  // the wall carries the whole column
  double worst = 0;
  for (int k = 0; k + 1 < N; ++k) {
    const double overlap = kD - (z[k + 1] - z[k]), expected = (N - 1 - k) * d1;
    worst = std::max(worst, std::abs(overlap - expected) / expected);
    EXPECT_NEAR(overlap, expected, 1e-4 * expected) << "contact above particle " << k;
  }
  EXPECT_LT(dem.stats().kinetic, 1e-20);
  if (test::rank_of(PETSC_COMM_WORLD) == 0)
    std::printf("  static overlaps: single %.4e m (m g/k_n %.4e m), column max rel. error %.1e\n", 0.5 * kD - single.x[2], d1, worst);
}
