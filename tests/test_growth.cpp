// Growth (docs/model.md §5): Hill coupling, modes, and the inverse-Gaussian cycle-time distribution.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "src/growth/growth.h"

using namespace tv;

namespace {
Geometry geom(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  return g;
}
}  // namespace

TEST(Growth, HillFunction) {
  EXPECT_DOUBLE_EQ(growth::hill(0.5, 0.5, 10), 0.5);
  EXPECT_NEAR(growth::hill(1.0, 0.5, 10), 1.0 / (1.0 + std::pow(0.5, 10)), 1e-15);
  EXPECT_EQ(growth::hill(0.0, 0.5, 10), 0.0);
  // alpha = 50 (an extreme case): no overflow, a near-step
  EXPECT_NEAR(growth::hill(2.0, 0.5, 50), 1.0, 1e-15);
  EXPECT_LT(growth::hill(0.25, 0.5, 50), 1e-15);
  EXPECT_GT(growth::hill(0.25, 0.5, 50), 0.0);
  EXPECT_EQ(growth::hill(1e-300, 0.5, 50), 0.0);
}

// tau_sd = 0: lambda_ref = nu exactly, so v_eq(T) = v0 + H(rho_A) nu v_ref T.
TEST(Growth, ModesDeterministic) {
  Tissue t = Tissue::from_polys(build_block(3, 1, 1));
  const Geometry g = geom(t);
  t.state.species = {"A", "I"};
  t.state.m.resize(2, 3);
  t.state.m << 0.0, 0.5, 2.0, 1, 1, 1;  // rho_A = 0, rho_sw, 2 (unit cubes)
  growth::Params p;
  p.tau_sd = 0;
  std::mt19937_64 rng(1);
  for (const char* mode : {"activator", "constant", "arrested"}) {
    p.mode = mode;
    growth::Growth gr(p);
    EXPECT_NEAR(gr.drift(), (p.v_th / 2) / p.tau_cycle, 1e-15);
    for (auto& v : t.state.v_eq) v = 1.0;
    for (int k = 0; k < 100; ++k) gr.advance(t, g, 0.1, rng);
    const double nuT = gr.drift() * 10.0;
    for (int j = 0; j < 3; ++j) {
      const double rho = t.state.m(0, j);
      const double H = std::string(mode) == "activator" ? growth::hill(rho, 0.5, 10)
                       : std::string(mode) == "constant" ? 1.0
                                                         : 0.0;
      EXPECT_NEAR(t.state.v_eq[j], 1.0 + H * nuT, 1e-12) << mode << " cell " << j;
    }
  }
  t.state.v_eq = {1.0, 4.0 / 3.0, 2.0};
  growth::Growth gr(p);
  EXPECT_EQ(gr.cells_to_divide(t), (std::vector<int>{1, 2}));
}

TEST(Growth, ActivatorModeNeedsTheSpecies) {
  Tissue t = Tissue::from_polys(build_block(2, 1, 1));
  const Geometry g = geom(t);
  std::mt19937_64 rng(1);
  growth::Growth gr(growth::Params{});
  try {
    gr.advance(t, g, 0.1, rng);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("species named A"), std::string::npos) << e.what();
  }
}

TEST(Growth, Validation) {
  growth::Params p;
  p.tau_cycle = 0;
  try {
    growth::validate(p);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "growth.tau_cycle must be > 0 (got 0)");
  }
  p = {};
  p.mode = "exponential";
  EXPECT_THROW(growth::validate(p), InvalidInput);
  p = {};
  p.hill = -1;
  EXPECT_THROW(growth::Growth{p}, InvalidInput);
}

// Cycle times: v_eq from v_th/2 to v_th under constant growth is the first passage of Brownian
// motion with drift, inverse-Gaussian with mean tau_cycle = 50 and s.d. tau_sd = 5.
// n = 1000 cycles. Sampling error of the mean: tau_sd / sqrt(n) = 0.158; of the s.d.:
// sigma sqrt((kappa_4 + 2) / (4 n)) with the IG excess kurtosis kappa_4 = 15 tau_sd^2 / tau_cycle^2
// = 0.15, i.e. 5 * sqrt(2.15 / 4000) = 0.116. Tolerances: 4 sampling errors plus the
// discretisation bias of recording the crossing at the end of a step of dt = 0.02 (overshoot
// <= dt + 0.6 sigma sqrt(dt) / nu ~ 0.08 time units).
TEST(Growth, CycleTimeDistribution) {
  Tissue t = Tissue::from_polys(build_block(10, 10, 1));
  const Geometry g = geom(t);
  growth::Params p;
  p.mode = "constant";
  growth::Growth gr(p);
  const int nc = t.num_cells();
  for (auto& v : t.state.v_eq) v = p.v_th / 2;
  std::vector<double> born(nc, 0.0), cycles;
  std::mt19937_64 rng(2024);
  const double dt = 0.02;
  const double sigma = std::sqrt(gr.diffusion());
  const double bias = dt + 0.6 * sigma * std::sqrt(dt) / gr.drift();
  double time = 0;
  while (cycles.size() < 1000) {
    gr.advance(t, g, dt, rng);
    time += dt;
    for (int j : gr.cells_to_divide(t)) {
      cycles.push_back(time - born[j]);
      born[j] = time;
      t.state.v_eq[j] = p.v_th / 2;  // what division does to each daughter
    }
  }
  const double n = static_cast<double>(cycles.size());
  const double mean = std::accumulate(cycles.begin(), cycles.end(), 0.0) / n;
  double ss = 0;
  for (double c : cycles) ss += (c - mean) * (c - mean);
  const double sd = std::sqrt(ss / (n - 1));
  EXPECT_NEAR(mean, p.tau_cycle, 4 * p.tau_sd / std::sqrt(n) + bias);
  EXPECT_NEAR(sd, p.tau_sd, 4 * p.tau_sd * std::sqrt((2 + 15 * 0.01) / (4 * n)) + bias);
}
