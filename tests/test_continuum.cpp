// The paper's continuum 1D model (Appendix B, Fig 9): dispersion relation and the runs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "src/continuum/continuum1d.h"
#include "src/continuum/dispersion.h"

using namespace tv::continuum;

// D_A/gamma = 0.01, D_I/gamma = 0.1: det(J - k^2 D) = 1 - 0.09 k^2 + 0.001 k^4 < 0 between the
// roots k^2 = (0.09 -+ sqrt(0.09^2 - 0.004)) / 0.002 (the trace is < 0 for every k > 0).
TEST(Continuum, DispersionBand) {
  const double s = std::sqrt(0.09 * 0.09 - 0.004);
  const double k_lo = std::sqrt((0.09 - s) / 0.002), k_hi = std::sqrt((0.09 + s) / 0.002);
  const auto band = gm_unstable_band(0.01, 0.1);
  EXPECT_NEAR(band[0], k_lo, 1e-12);
  EXPECT_NEAR(band[1], k_hi, 1e-12);
  for (double k = 0.05; k < 12; k += 0.05) {
    const double sig = gm_growth_rate(k * k, 0.01, 0.1);
    if (k < k_lo - 1e-9 || k > k_hi + 1e-9) {
      EXPECT_LE(sig, 0) << k;
    }
    if (k > k_lo + 1e-9 && k < k_hi - 1e-9) {
      EXPECT_GT(sig, 0) << k;
    }
  }
  // The paper (Fig 9a): positive for 4.0 <= k <= 8.5 among the modes sin(n x / 2) that fit
  // Dirichlet ends on [0, 2 pi] (k = n/2): exactly the half-integers 4.0 ... 8.5.
  for (int n = 1; n < 24; ++n) {
    const double k = n / 2.0;
    EXPECT_EQ(gm_growth_rate(k * k, 0.01, 0.1) > 0, k >= 4.0 && k <= 8.5) << k;
  }
  // k_max: against a fine scan; the paper reads "around 5.5" off its figure.
  const double km = gm_k_max(0.01, 0.1);
  double best = 0, best_k = 0;
  for (double k = 3.6; k < 8.8; k += 1e-4) {
    const double sig = gm_growth_rate(k * k, 0.01, 0.1);
    if (sig > best) best = sig, best_k = k;
  }
  EXPECT_NEAR(km, best_k, 2e-4);
  EXPECT_NEAR(km, 5.5, 0.25);
  EXPECT_EQ(gm_unstable_band(0.1, 0.1)[1], 0.0);  // equal diffusion: no Turing band
}

TEST(Continuum, PeakCount) {
  std::vector<double> a;
  for (int i = 0; i <= 400; ++i) a.push_back(1 + std::sin(4 * 2 * M_PI * i / 400.0));
  EXPECT_EQ(count_peaks(a), 4);
  EXPECT_EQ(count_peaks(std::vector<double>(10, 1.0)), 0);
}

// Fig 9c: a start at 1 + sin 4x stays at k = 4; Fig 9d: and keeps its 4 waves while the domain
// grows slowly from 2 pi to 4 pi (k = 2 at the end). Fast growth inserts peaks (shown below),
// so the slow-growth check can fail.
TEST(Continuum, SinStartKeepsFourWaves) {
  Params1D p;
  p.points = 151;
  p.dt = 0.05;
  p.init = "sin";
  p.k0 = 4;
  p.t_end = 200;
  auto r = run_continuum1d(p);
  EXPECT_EQ(r.peaks, 4);
  EXPECT_NEAR(r.k, 4.0, 1e-12);
  EXPECT_GT(*std::max_element(r.A.begin(), r.A.end()), 1.5);  // a real pattern, not the uniform state

  p.grow_to = 4 * M_PI;
  p.grow_time = 400;
  p.t_end = 500;
  r = run_continuum1d(p);
  EXPECT_NEAR(r.length, 4 * M_PI, 1e-12);
  EXPECT_EQ(r.peaks, 4);
  EXPECT_NEAR(r.k, 2.0, 1e-12);

  p.grow_time = 10;  // not quasi-static: new peaks appear
  p.t_end = 300;
  r = run_continuum1d(p);
  EXPECT_GT(r.peaks, 4);
}

// Fig 9b: random starts settle inside the unstable band (paper: k = 5.0 - 6.5).
TEST(Continuum, RandomStartsSettleInBand) {
  Params1D p;
  p.points = 151;
  p.dt = 0.05;
  p.t_end = 200;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    p.seed = seed;
    const auto r = run_continuum1d(p);
    EXPECT_GE(r.k, 4.0) << seed;
    EXPECT_LE(r.k, 8.5) << seed;
  }
}

TEST(Continuum, CommandLine) {
  const std::string bin = TV_BINARY;
  const std::string out = ::testing::TempDir() + "/disp.csv";
  ASSERT_EQ(std::system((bin + " dispersion --dA 0.01 --dI 0.1 --points 11 --quiet > " + out).c_str()), 0);
  std::ifstream f(out);
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "k,sigma");
  int rows = 0;
  while (std::getline(f, line)) ++rows;
  EXPECT_EQ(rows, 11);
  EXPECT_EQ(WEXITSTATUS(std::system((bin + " dispersion --dA -1 --dI 0.1 2>/dev/null >/dev/null").c_str())), 1);
  EXPECT_EQ(WEXITSTATUS(std::system((bin + " dispersion --dA 0.01 --dI 0.1 --bogus 2>/dev/null >/dev/null").c_str())), 2);
  const std::string prof = ::testing::TempDir() + "/prof.csv";
  const std::string cmd = bin + " continuum1d --init sin --k0 4 --points 101 --dt 0.05 --t-end 50 --quiet -o " + prof + " > " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream k(out);
  double kval = 0;
  k >> kval;
  EXPECT_EQ(kval, 4.0);
  std::ifstream pf(prof);
  std::getline(pf, line);
  EXPECT_EQ(line, "x,A,I");
  EXPECT_EQ(WEXITSTATUS(std::system((bin + " continuum1d --init cos 2>/dev/null >/dev/null").c_str())), 1);
  std::remove(out.c_str());
  std::remove(prof.c_str());
}
