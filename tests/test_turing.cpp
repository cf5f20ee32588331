// The discrete Turing module: transport conservation, fixed points, linear growth rates against
// the dispersion relation, integrator orders, stability limit, blow-up detection, input errors.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "src/continuum/dispersion.h"
#include "src/random/random.h"
#include "src/turing/turing.h"

using namespace tv;

namespace {

Geometry geom(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  return g;
}

// A block of cubes with every vertex moved at random by up to `amp`: unequal volumes and areas.
Tissue distorted_block(int nx, int ny, int nz, double amp, std::uint64_t seed) {
  Tissue t = Tissue::from_polys(build_block(nx, ny, nz));
  std::mt19937_64 rng(seed);
  for (Eigen::Index i = 0; i < t.X.size(); ++i) t.X.data()[i] += rnd::uniform(rng, -amp, amp);
  return t;
}

// Dense area-weighted Laplacian L (L_jj = sum s_jk, L_jk = -s_jk).
Eigen::MatrixXd dense_laplacian(const Tissue& t, const Geometry& g) {
  const int n = t.num_cells();
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n, n);
  for (int f : t.topo.interior_faces) {
    const int a = t.topo.face_cell0[f], b = t.topo.face_cell1[f];
    const double s = g.face_area[f];
    L(a, a) += s;
    L(b, b) += s;
    L(a, b) -= s;
    L(b, a) -= s;
  }
  return L;
}

const char* kIntegrators[] = {"euler", "imex", "imex2"};

}  // namespace

TEST(Turing, PureTransportConservesAndKeepsUniform) {
  Tissue t = distorted_block(4, 3, 2, 0.15, 7);
  const Geometry g = geom(t);
  ASSERT_GT(g.cell_volume.maxCoeff() - g.cell_volume.minCoeff(), 0.05);  // really unequal volumes
  for (const char* integ_solver :
       {"euler", "imex", "imex2", "imex/cg", "imex2/cg", "split/cg", "ros2", "ros3p", "ros34pw2", "rodas4"}) {
    const std::string is = integ_solver;
    const char* integ = integ_solver;
    chem::Params p;
    p.model = "diffusion";
    p.init_mean = {{"A", 0.5}, {"B", 0.2}, {"C", 1.0}};  // three species, three rates
    p.mu = {{"A", 1.0}, {"B", 0.1}, {"C", 10.0}};
    p.integrator = is.substr(0, is.find('/'));
    p.linear_solver = is.find("/cg") != std::string::npos ? "cg" : "cholesky";
    p.dt = p.integrator == "euler" ? 2e-3 : 0.05;
    p.tolerance = 1e-12;
    chem::Turing tur(p);
    tur.initialise(t, g, 11);
    ASSERT_EQ(t.state.m.rows(), 3);
    const Eigen::VectorXd total0 = t.state.m.rowwise().sum();
    tur.advance(t, g, 1.0);
    const Eigen::VectorXd total1 = t.state.m.rowwise().sum();
    for (int s = 0; s < 3; ++s) EXPECT_NEAR(total1[s], total0[s], 1e-13 * total0[s]) << integ << " species " << s;
    // transport really acted: the concentrations moved toward their mean
    Eigen::MatrixXd rho1 = t.state.m;
    for (int j = 0; j < t.num_cells(); ++j) rho1.col(j) /= g.cell_volume[j];
    EXPECT_LT(rho1.row(2).maxCoeff() - rho1.row(2).minCoeff(), 0.5) << integ;

    // uniform concentration, unequal volumes: stays uniform
    for (int s = 0; s < 3; ++s)
      for (int j = 0; j < t.num_cells(); ++j) t.state.m(s, j) = (s + 1) * 0.3 * g.cell_volume[j];
    tur.advance(t, g, 0.5);
    for (int s = 0; s < 3; ++s)
      for (int j = 0; j < t.num_cells(); ++j)
        EXPECT_NEAR(t.state.m(s, j) / g.cell_volume[j], (s + 1) * 0.3, 1e-13) << integ;
  }
}

TEST(Turing, UniformSteadyStateIsFixedPoint) {
  Tissue t = distorted_block(3, 3, 2, 0.15, 3);
  const Geometry g = geom(t);
  for (const char* model : {"gierer-meinhardt", "schnakenberg"})
    for (const char* integ : {"euler", "imex", "imex2", "split", "ros2", "ros3p", "ros34pw2", "rodas4"}) {
      chem::Params p;
      p.model = model;
      p.rho_u = 1.7;
      p.gamma = 3;
      p.integrator = integ;
      p.dt = 1e-3;
      chem::Turing tur(p);
      const auto ss = tur.law().uniform_steady_state();
      ASSERT_EQ(ss.size(), 2u);
      p.init = "constant";
      p.init_mean = {{"A", ss[0]}, {"I", ss[1]}};
      chem::Turing fixed(p);
      fixed.initialise(t, g, 1);
      fixed.advance(t, g, 0.5);
      for (int j = 0; j < t.num_cells(); ++j)
        for (int s = 0; s < 2; ++s)
          EXPECT_NEAR(t.state.m(s, j) / g.cell_volume[j], ss[s], 1e-12 * ss[s]) << model << " " << integ;
    }
}

// docs/model.md §4: with uniform volumes, a perturbation along an eigenvector u of L (L u = l u) and the
// unstable eigenvector e of J - l diag(chi phi, phi) grows like exp(gamma sigma(l) t).
TEST(Turing, LinearModeGrowsAtDispersionRate) {
  Tissue t = Tissue::from_polys(build_block(8, 8, 1));  // unit cubes: v = 1, s = 1
  const Geometry g = geom(t);
  const Eigen::MatrixXd L = dense_laplacian(t, g);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(L);
  const double phi = 10, gamma = 1, rho_u = 1;
  // chi = 0.01: the most unstable mode; chi = 0.1: a decaying mode with a real eigenvalue
  for (const double chi : {0.01, 0.1}) {
  const double dA = chi * phi, dI = phi;
  int which = -1;
  for (int i = 1; i < L.rows(); ++i) {
    const auto m = continuum::gm_mode(eig.eigenvalues()[i], dA, dI);
    if (chi < 0.05 && (which < 0 || m.sigma > continuum::gm_growth_rate(eig.eigenvalues()[which], dA, dI))) which = i;
    if (chi > 0.05 && which < 0 && m.imag == 0 && m.sigma < -0.2 && m.sigma > -1.5) which = i;
  }
  ASSERT_GE(which, 0) << chi;
  {
    const double ell = eig.eigenvalues()[which];
    const Eigen::VectorXd u = eig.eigenvectors().col(which);
    const auto mode = continuum::gm_mode(ell, dA, dI);
    ASSERT_EQ(mode.imag, 0.0);
    for (const char* integ : kIntegrators) {
      chem::Params p;
      p.chi = chi;
      p.phi = phi;
      p.gamma = gamma;
      p.rho_u = rho_u;
      p.integrator = integ;
      p.dt = 1e-3;
      chem::Turing tur(p);
      tur.initialise(t, g, 1);
      const double eps = 1e-7, T = 3.0;
      for (int j = 0; j < t.num_cells(); ++j) {
        t.state.m(0, j) = rho_u + eps * mode.vec[0] * u[j];
        t.state.m(1, j) = rho_u + eps * mode.vec[1] * u[j];
      }
      tur.advance(t, g, T);
      const double amp = (t.state.m.row(0).transpose().array() - rho_u).matrix().dot(u) / (eps * mode.vec[0]);
      const double rate = std::log(amp) / (gamma * T);
      // The scheme's own rate for this mode: the spectral radius of its 2x2 amplification
      // matrix G per step (Euler: I + h(J - lD); IMEX: (I + h lD)^-1 (I + hJ)); the measured rate
      // must sit within twice that O(h) discretisation error of sigma, plus 1e-4 for the
      // nonlinear term (relative size eps e^{sigma T} < 1e-5) and the O(h) mis-alignment of the
      // seed with G's eigenvector (decays away, < 1e-4 / T).
      const double h = gamma * p.dt;
      Eigen::Matrix2d J;
      J << 1, -1, 2, -1;
      Eigen::Matrix2d D = Eigen::Vector2d(dA, dI).asDiagonal();
      Eigen::Matrix2d G = std::string(integ) == "euler"
                              ? Eigen::Matrix2d(Eigen::Matrix2d::Identity() + h * (J - ell * D))
                              : Eigen::Matrix2d((Eigen::Matrix2d::Identity() + h * ell * D).inverse() *
                                                (Eigen::Matrix2d::Identity() + h * J));
      const double rate_h = std::log(G.eigenvalues().cwiseAbs().maxCoeff()) / h;
      // (IMEX BDF2 is second order: its error is bounded by the IMEX Euler one used for it here.)
      const double tol = 2 * std::abs(rate_h - mode.sigma) + 1e-4;
      EXPECT_NEAR(rate, mode.sigma, tol) << integ << " ell = " << ell;
      // and the one-step schemes follow their own amplification factor (seed mis-alignment only)
      if (std::string(integ) != "imex2") {
        EXPECT_NEAR(rate, rate_h, 1e-4) << integ << " ell = " << ell;
      }
    }
  }
  }
}

// Convergence orders on a distorted block: first for Euler and IMEX Euler, second for IMEX BDF2.
TEST(Turing, IntegratorOrders) {
  Tissue t = distorted_block(4, 4, 1, 0.1, 5);
  const Geometry g = geom(t);
  chem::Params p;
  p.chi = 0.1;
  p.gamma = 1;
  p.init_mean = {{"A", 1.0}, {"I", 1.0}};  // rho_I >= ... away from 0: smooth solution
  auto run = [&](const char* integ, double dt) {
    chem::Params q = p;
    q.integrator = integ;
    q.dt = dt;
    chem::Turing tur(q);
    tur.initialise(t, g, 9);
    for (int j = 0; j < t.num_cells(); ++j) t.state.m(1, j) += 0.5 * g.cell_volume[j];  // rho_I in [0.5, 2.5]
    tur.advance(t, g, 1.0);
    return Eigen::MatrixXd(t.state.m);
  };
  const Eigen::MatrixXd ref = run("imex2", 5e-5);
  for (const char* integ : kIntegrators) {
    const double e1 = (run(integ, 0.002) - ref).norm(), e2 = (run(integ, 0.001) - ref).norm();
    // observed order log2(e(h)/e(h/2)) within 0.2 of the scheme's order (the reference's own
    // error, ~(5e-5/1e-3)^2 = 1/400 of e2, is negligible)
    const double order = std::log2(e1 / e2);
    EXPECT_NEAR(order, std::string(integ) == "imex2" ? 2.0 : 1.0, 0.2) << integ << " " << e1 << " " << e2;
  }
}

TEST(Turing, StabilityLimitEstimate) {
  Tissue t = Tissue::from_polys(build_block(8, 8, 1));
  const Geometry g = geom(t);
  chem::Params p;
  p.gamma = 100;
  p.init = "constant";
  p.init_mean = {{"A", 1.0}, {"I", 1.0}};
  chem::Turing tur(p);
  tur.initialise(t, g, 1);
  // Analytic: the Neumann 8x8 grid Laplacian has l_max = 8 sin^2(7 pi / 16); the most negative
  // eigenvalue of gamma (J - l diag(chi phi, phi)) there is gamma (tr - sqrt(tr^2 - 4 det)) / 2.
  const double l = 8 * std::pow(std::sin(7 * M_PI / 16), 2);
  const double a = 1 - 1.0 * l, d = -1 - 10 * l, tr = a + d, det = a * d + 2;
  const double lam = 100 * 0.5 * (tr - std::sqrt(tr * tr - 4 * det));
  const double exact = 2 / std::abs(lam);
  const double est = tur.explicit_stability_limit(t, g);
  EXPECT_NEAR(est, exact, 1e-3 * exact);
  EXPECT_NEAR(tur.explicit_stability_limit_at_steady_state(t, g), exact, 1e-3 * exact);
  const double bound = tur.explicit_stability_bound(t, g);
  EXPECT_LE(bound, exact);
  EXPECT_GT(bound, 0.4 * exact);
  // below the limit a tiny checkerboard-like noise stays tiny; above it Euler blows up
  auto perturb = [&] {
    std::mt19937_64 rng(3);
    for (int j = 0; j < t.num_cells(); ++j) {
      t.state.m(0, j) = 1 + 1e-6 * rnd::uniform(rng, -1, 1);
      t.state.m(1, j) = 1 + 1e-6 * rnd::uniform(rng, -1, 1);
    }
  };
  for (double f : {0.95, 1.05}) {
    chem::Params q = p;
    q.dt = f * exact;
    chem::Turing e(q);
    e.initialise(t, g, 1);
    perturb();
    if (f < 1) {
      EXPECT_NO_THROW(e.advance(t, g, 1000 * q.dt));
      EXPECT_LT((t.state.m.array() - 1).abs().maxCoeff(), 1e-3);
    } else {
      EXPECT_THROW(e.advance(t, g, 1000 * q.dt), SimulationError);
    }
  }
}

TEST(Turing, BlowUpIsDetectedWithClearMessage) {
  Tissue t = Tissue::from_polys(build_block(8, 8, 1));
  const Geometry g = geom(t);
  chem::Params p;
  p.gamma = 100;  // mu_I = 1000: Euler's limit ~2.6e-4 < dt = 5e-4
  p.dt = 5e-4;
  p.guards = false;  // the blow-up itself (the guards refuse this step before it is taken, below)
  chem::Turing tur(p);
  tur.initialise(t, g, 42);
  try {
    tur.advance(t, g, 1.0);
    FAIL() << "Euler past its stability limit did not blow up";
  } catch (const SimulationError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cell id"), std::string::npos) << msg;
    EXPECT_NE(msg.find("t = "), std::string::npos) << msg;
    EXPECT_NE(msg.find("step "), std::string::npos) << msg;
    EXPECT_NE(msg.find("exceeds the explicit stability limit"), std::string::npos) << msg;
    EXPECT_NE(msg.find("ros2"), std::string::npos) << msg;
  }
  // With the guards (the default) the same step is refused before it is run, for Euler and for
  // IMEX (whose explicit reaction step is past its limit where rho_I starts near 0).
  for (const char* integ : {"euler", "imex"}) {
    chem::Params q = p;
    q.guards = true;
    q.integrator = integ;
    chem::Turing guarded(q);
    guarded.initialise(t, g, 42);
    const Eigen::MatrixXd m0 = t.state.m;
    try {
      guarded.advance(t, g, 1.0);
      FAIL() << integ << " past its step limit was not refused";
    } catch (const SimulationError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("refused"), std::string::npos) << msg;
      EXPECT_NE(msg.find("cell id"), std::string::npos) << msg;
      EXPECT_NE(msg.find("stability limit"), std::string::npos) << msg;
    }
    EXPECT_EQ(t.state.m, m0);
  }
  // IMEX below its reaction limit runs and stays positive.
  p.guards = true;
  p.integrator = "imex";
  chem::Turing probe(p);
  probe.initialise(t, g, 42);
  p.dt = 0.5 * probe.step_limit(t, g).limit;
  chem::Turing imex(p);
  imex.initialise(t, g, 42);
  chem::Stats st;
  EXPECT_NO_THROW(st = imex.advance(t, g, 0.05));
  EXPECT_GT(st.min_m, 0);
}

TEST(Turing, ExhaustedInhibitorIsReported) {
  Tissue t = Tissue::from_polys(build_block(2, 2, 1));
  const Geometry g = geom(t);
  chem::Params p;
  p.init = "constant";
  chem::Turing tur(p);
  tur.initialise(t, g, 1);
  t.state.m(1, 2) = 0;  // rho_I = 0 in cell 2
  try {
    tur.advance(t, g, 0.01);
    FAIL();
  } catch (const SimulationError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cell id 2"), std::string::npos) << msg;
  }
}

TEST(Turing, FactorisationFollowsGeometry) {
  Tissue t = distorted_block(3, 3, 1, 0.1, 2);
  const Geometry g1 = geom(t);
  chem::Params p;
  p.integrator = "imex";
  p.linear_solver = "cholesky";  // the cached factorisation is what this test is about
  p.dt = 0.01;
  chem::Turing a(p);
  a.initialise(t, g1, 4);
  a.advance(t, g1, 0.1);
  for (Eigen::Index i = 0; i < t.X.size(); i += 3) t.X.data()[i] *= 1.2;  // stretch in x
  const Geometry g2 = geom(t);
  const Eigen::MatrixXd m0 = t.state.m;
  a.advance(t, g2, 0.1);
  const Eigen::MatrixXd m_cached = t.state.m;
  t.state.m = m0;
  chem::Turing b(p);
  b.advance(t, g2, 0.1);
  EXPECT_EQ((m_cached - t.state.m).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Turing, InitialValues) {
  Tissue t = distorted_block(4, 4, 2, 0.1, 8);
  const Geometry g = geom(t);
  chem::Params p;
  chem::Turing tur(p);
  tur.initialise(t, g, 123);
  ASSERT_EQ(t.state.species, (std::vector<std::string>{"A", "I"}));
  const Eigen::MatrixXd first = t.state.m;
  tur.initialise(t, g, 123);
  EXPECT_EQ((first - t.state.m).cwiseAbs().maxCoeff(), 0.0);  // seeded
  for (int j = 0; j < t.num_cells(); ++j) {
    const double ra = t.state.m(0, j) / g.cell_volume[j], ri = t.state.m(1, j) / g.cell_volume[j];
    EXPECT_GE(ra, 0);
    EXPECT_LT(ra, 1.0 + 1e-12);  // uniform on [0, 2 * 0.5]
    EXPECT_GE(ri, 0);
    EXPECT_LT(ri, 0.2 + 1e-12);
  }
  tur.initialise(t, g, 124);
  EXPECT_GT((first - t.state.m).cwiseAbs().maxCoeff(), 0.0);

  // CSV: concentrations per stable id; m = rho v
  const std::string path = ::testing::TempDir() + "/turing_init.csv";
  {
    std::ofstream f(path);
    f << "id,A,I\n";
    for (int j = t.num_cells() - 1; j >= 0; --j) f << t.state.id[j] << "," << 0.1 * j << "," << 1 + j << "\n";
  }
  p.init = "csv";
  p.init_csv = path;
  chem::Turing csv(p);
  csv.initialise(t, g, 0);
  for (int j = 0; j < t.num_cells(); ++j) {
    EXPECT_NEAR(t.state.m(0, j), 0.1 * j * g.cell_volume[j], 1e-15);
    EXPECT_NEAR(t.state.m(1, j), (1 + j) * g.cell_volume[j], 1e-14);
  }
  {
    std::ofstream f(path);
    f << "id,A,I\n0,0.5,x\n";
  }
  try {
    csv.initialise(t, g, 0);
    FAIL();
  } catch (const ReadError& e) {
    EXPECT_NE(std::string(e.what()).find("turing_init.csv:2"), std::string::npos) << e.what();
  }
  {
    std::ofstream f(path);
    f << "id,A,I\n0,0.5,1\n";
  }
  try {
    csv.initialise(t, g, 0);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("no row for cell id 1"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(Turing, ValidationNamesTheKey) {
  auto message = [](chem::Params p) -> std::string {
    try {
      chem::validate(p);
    } catch (const InvalidInput& e) {
      return e.what();
    }
    return "";
  };
  chem::Params p;
  EXPECT_EQ(message(p), "");
  p.chi = -1;
  EXPECT_EQ(message(p), "turing.chi must be > 0 (got -1)");
  p = {};
  p.dt = 0;
  EXPECT_EQ(message(p), "turing.dt must be > 0 (got 0)");
  p = {};
  p.linear_tolerance = 1e-20;  // below what BiCGSTAB can reach in double precision
  EXPECT_EQ(message(p), "turing.linear_tolerance must be 0 (the default: 0.1 step_tolerance within [1e-12, 1e-6]) or in [1e-14, 0.01] (got 1e-20)");
  p.linear_tolerance = 0.1;
  EXPECT_NE(message(p).find("turing.linear_tolerance"), std::string::npos);
  p = {};
  p.model = "oregonator";
  EXPECT_NE(message(p).find("unknown reaction law \"oregonator\""), std::string::npos);
  p = {};
  p.integrator = "rk4";
  EXPECT_NE(message(p).find("turing.integrator"), std::string::npos);
  p = {};
  p.init_mean["Z"] = 1;
  EXPECT_NE(message(p).find("turing.init_mean.Z"), std::string::npos);
  p = {};
  p.init = "csv";
  EXPECT_NE(message(p).find("turing.init_csv"), std::string::npos);
  EXPECT_THROW(chem::Turing{p}, InvalidInput);
}

TEST(Turing, DtInUnitsOfInverseGamma) {
  chem::Params p;
  p.gamma = 100;
  p.dt = 0.05;
  p.dt_unit = "1/gamma";
  EXPECT_DOUBLE_EQ(p.step(), 5e-4);
}

TEST(Turing, NewReactionLawWithoutTouchingTransport) {
  // A linear decay law registered from outside: dm/dt = transport - k v rho.
  class Decay final : public chem::ReactionLaw {
   public:
    std::string name() const override { return "decay-test"; }
    std::vector<std::string> species() const override { return {"A", "I"}; }
    std::vector<double> transport() const override { return {0.0, 0.0}; }
    void rates(const double* r, double* out) const override {
      out[0] = -2 * r[0];
      out[1] = -2 * r[1];
    }
    void jacobian(const double*, double* J) const override {
      J[0] = -2, J[1] = 0, J[2] = 0, J[3] = -2;
    }
  };
  chem::register_reaction("decay-test", [](const chem::Params&) { return std::make_unique<Decay>(); });
  Tissue t = Tissue::from_polys(build_block(2, 1, 1));
  const Geometry g = geom(t);
  chem::Params p;
  p.model = "decay-test";
  p.init = "constant";
  p.integrator = "imex";
  p.dt = 1e-4;
  chem::Turing tur(p);
  tur.initialise(t, g, 0);
  tur.advance(t, g, 0.5);
  // IMEX Euler on m' = -2m: (1 - 2h)^n, within O(h) of exp(-1)
  EXPECT_NEAR(t.state.m(0, 0), 0.5 * std::pow(1 - 2e-4, 5000), 1e-12);
}

// The same conservation and uniformity on the three builders' tissues (small, to stay fast).
TEST(Turing, PureTransportOnBuiltTissues) {
  const std::pair<const char*, PolyTissue> tissues[] = {
      {"sheet", build_sheet(30, 1)}, {"vesicle", build_vesicle(40, 2)}, {"aggregate", build_aggregate(30, 3)}};
  for (const auto& [kind, poly] : tissues) {
    Tissue t = Tissue::from_polys(poly);
    const Geometry g = geom(t);
    for (const char* integ : {"euler", "imex"}) {
      chem::Params p;
      p.model = "diffusion";
      p.init_mean = {{"A", 0.5}, {"I", 0.1}};
      p.mu = {{"A", 1.0}, {"I", 10.0}};
      p.integrator = integ;
      chem::Turing tur(p);
      tur.initialise(t, g, 5);
      p.dt = 0.5 * tur.explicit_stability_limit(t, g);  // Euler inside its limit on this tissue
      chem::Turing run(p);
      const Eigen::VectorXd total0 = t.state.m.rowwise().sum();
      run.advance(t, g, 200 * p.dt);
      const Eigen::VectorXd total1 = t.state.m.rowwise().sum();
      for (int s = 0; s < 2; ++s) EXPECT_NEAR(total1[s], total0[s], 1e-13 * total0[s]) << kind << " " << integ;
      for (int j = 0; j < t.num_cells(); ++j) t.state.m.col(j) = Eigen::Vector2d(0.7, 0.2) * g.cell_volume[j];
      run.advance(t, g, 100 * p.dt);
      for (int j = 0; j < t.num_cells(); ++j) {
        EXPECT_NEAR(t.state.m(0, j) / g.cell_volume[j], 0.7, 1e-13) << kind << " " << integ;
        EXPECT_NEAR(t.state.m(1, j) / g.cell_volume[j], 0.2, 1e-13) << kind << " " << integ;
      }
    }
  }
}

// CG and Cholesky solve the same systems: results agree to the CG tolerance, and CG counts its work.
TEST(Turing, ConjugateGradientsMatchCholesky) {
  Tissue t = distorted_block(5, 4, 2, 0.1, 12);
  const Geometry g = geom(t);
  chem::Params p;
  p.guards = false;  // the solvers are compared on a step the guards would refuse (reaction limit)
  p.gamma = 100;  // stiff transport: mu_I dt lambda_max ~ 40
  p.integrator = "imex";
  p.linear_solver = "cholesky";
  p.dt = 5e-3;
  chem::Turing chol(p);
  chol.initialise(t, g, 3);
  const Eigen::MatrixXd m0 = t.state.m;
  chol.advance(t, g, 0.05);
  const Eigen::MatrixXd m_chol = t.state.m;
  p.linear_solver = "cg";
  p.tolerance = 1e-12;
  chem::Turing cg(p);
  t.state.m = m0;
  const auto st = cg.advance(t, g, 0.05);
  EXPECT_GT(st.solver_iterations, 0);
  EXPECT_LT((t.state.m - m_chol).cwiseAbs().maxCoeff(), 1e-9 * m_chol.cwiseAbs().maxCoeff());
}

// The chemistry of the order tests, at fixed steps dt (every step accepted at the largest step).
chem::Params order_params(const char* integ, double dt) {
  chem::Params q;
  q.chi = 0.1;
  q.gamma = 1;
  q.init_mean = {{"A", 1.0}, {"I", 1.0}};
  q.integrator = integ;
  q.dt = dt;
  q.step_tolerance = 1e10;     // every step accepted at the largest step dt
  q.linear_tolerance = 1e-12;  // stage solves far below the finest errors
  return q;
}

// ROS2 is second order: with the controller switched off (tolerance so loose that every step is
// accepted at the largest step) halving dt divides the error by ~4 (same setup as IntegratorOrders).
TEST(Turing, Ros2IsSecondOrder) {
  Tissue t = distorted_block(4, 4, 1, 0.1, 5);
  const Geometry g = geom(t);
  auto run = [&](const char* integ, double dt, double tol) {
    chem::Params q = order_params(integ, dt);
    q.step_tolerance = tol;
    q.linear_tolerance = 0;  // the default
    chem::Turing tur(q);
    tur.initialise(t, g, 9);
    for (int j = 0; j < t.num_cells(); ++j) t.state.m(1, j) += 0.5 * g.cell_volume[j];
    tur.set_adaptive_step(dt);  // start at the largest step
    const auto st = tur.advance(t, g, 1.0);
    if (tol > 1e9) {
      EXPECT_EQ(st.rejected_steps, 0) << integ << " " << dt;
    }
    return Eigen::MatrixXd(t.state.m);
  };
  const Eigen::MatrixXd ref = run("imex2", 5e-5, 1);
  const double e1 = (run("ros2", 0.02, 1e10) - ref).norm(), e2 = (run("ros2", 0.01, 1e10) - ref).norm();
  EXPECT_NEAR(std::log2(e1 / e2), 2.0, 0.2) << e1 << " " << e2;
  // with the controller on, the error follows the tolerance: 1e-6 beats 1e-3 by > 10x
  const double a3 = (run("ros2", 0.1, 1e-3) - ref).norm(), a6 = (run("ros2", 0.1, 1e-6) - ref).norm();
  EXPECT_LT(a6, a3 / 10) << a3 << " " << a6;
}

// Observed orders of euler, imex, imex2, ros2, ros3p, ros34pw2 and rodas4 (controller off: fixed steps)
// at gamma = 1 on a
// small tissue over one time unit, with a tolerance derived from the runs instead of a fixed one.
// With e(h) = C h^p (1 + D h + ...), the observed order p_k = log2(e(h_k) / e(h_k / 2)) deviates from
// p by ~D h_k / (2 ln 2), halving with each halving of h; so at the finest pair |p_2 - p| is about
// |p_1 - p_2| (the drift between the two pairs). The reference's own error e_ref (estimated from a
// second reference at twice its step: their difference is ~3 e_ref for a second-order method) can
// shift each log2 ratio by up to log2((e + e_ref) / (e - e_ref)) at the finest error e. Tolerance:
// twice the drift plus twice that shift. The drift itself must be small (the runs are in their
// asymptotic range), or the check would be vacuous.
struct OrderCase {
  const char* integ;
  double h;
  double order;
  bool at_least = false;  // the order or above (a method whose next error term dominates here)
};
// The check described above, for run(integ, dt) at h, h/2, h/4 against ref (own error e_ref).
template <class Run>
void check_observed_order(const OrderCase& c, Run&& run, const Eigen::MatrixXd& ref, double e_ref,
                          const char* what = "") {
  const double e0 = (run(c.integ, c.h) - ref).norm(), e1 = (run(c.integ, c.h / 2) - ref).norm(),
               e2 = (run(c.integ, c.h / 4) - ref).norm();
  ASSERT_GT(e2, 10 * e_ref) << c.integ << what << ": the reference does not resolve the finest run";
  const double p1 = std::log2(e0 / e1), p2 = std::log2(e1 / e2);
  const double drift = std::abs(p1 - p2), shift = std::log2((e2 + e_ref) / (e2 - e_ref));
  EXPECT_LT(drift, 0.25) << c.integ << what << ": not in the asymptotic range (orders " << p1 << ", " << p2 << ")";
  if (c.at_least)
    EXPECT_GT(p2, c.order - 2 * drift - 2 * shift)
        << c.integ << what << ": errors " << e0 << " " << e1 << " " << e2 << ", e_ref " << e_ref;
  else
    EXPECT_NEAR(p2, c.order, 2 * drift + 2 * shift)
        << c.integ << what << ": errors " << e0 << " " << e1 << " " << e2 << ", e_ref " << e_ref;
  std::printf("%-8s%s observed orders %.3f, %.3f (theory %g; tolerance %.3f)\n", c.integ, what, p1, p2, c.order,
              2 * drift + 2 * shift);
}

TEST(Turing, ObservedOrdersMatchTheoryWithinDerivedTolerance) {
  Tissue t = distorted_block(4, 4, 1, 0.1, 5);
  const Geometry g = geom(t);
  auto run = [&](const char* integ, double dt) {
    chem::Turing tur(order_params(integ, dt));
    tur.initialise(t, g, 9);
    for (int j = 0; j < t.num_cells(); ++j) t.state.m(1, j) += 0.5 * g.cell_volume[j];  // rho_I in [0.5, 2.5]
    tur.set_adaptive_step(dt);
    tur.advance(t, g, 1.0);
    return Eigen::MatrixXd(t.state.m);
  };
  auto check = [&](const OrderCase& c, const Eigen::MatrixXd& ref, double e_ref) {
    check_observed_order(c, run, ref, e_ref);
  };
  const Eigen::MatrixXd ref = run("imex2", 5e-5), ref2 = run("imex2", 1e-4);
  const double e_ref = (ref2 - ref).norm() / 3;
  for (const OrderCase& c :
       {OrderCase{"euler", 0.004, 1}, OrderCase{"imex", 0.004, 1}, OrderCase{"imex2", 0.004, 2},
        OrderCase{"ros2", 0.02, 2}})
    check(c, ref, e_ref);
  // The order-3 Rosenbrock methods (ros3p, ros34pw2): imex2 at 5e-5 is not accurate enough for
  // them, so each is measured against the other one at fixed steps of 1/800 (an independent
  // method), whose own error is |u(2 h) - u(h)| / 7 for a third-order method.
  for (const auto& [integ, other] : {std::pair{"ros3p", "ros34pw2"}, std::pair{"ros34pw2", "ros3p"}}) {
    const Eigen::MatrixXd r = run(other, 1.0 / 800), r2 = run(other, 1.0 / 400);
    check(OrderCase{integ, 0.02, 3}, r, (r2 - r).norm() / 7);
  }
  // rodas4 (order 4; its coded coefficients satisfy the eight order-4 conditions of Hairer &
  // Wanner's Table 7.1 to 2e-16, docs/turing.md) against ros34pw2 at 1/12800 (its own error
  // |u(2 h) - u(h)| / 7). Here its observed orders are 4.65 and 4.59 from h = 0.02 (errors falling
  // 25x per halving: the h^5 term still dominates, as in a pre-asymptotic range), so the check is
  // one-sided: at least order 4 within the derived tolerance.
  {
    const Eigen::MatrixXd r = run("ros34pw2", 1.0 / 12800), r2 = run("ros34pw2", 1.0 / 6400);
    check(OrderCase{"rodas4", 0.02, 4, true}, r, (r2 - r).norm() / 7);
  }
}

// turing.geometry = "linear": within a call the cell volumes and face areas move linearly in time
// from a start geometry g0 to the call's g1 (here the block stretched by 1.3 in x, squeezed by 0.8
// in z: volumes x1.04, areas x0.8-1.3), so the ODE is non-autonomous and the tableau methods add
// its time derivative (gamma_i h f_t) and evaluate each stage at its time t + alpha_i h. Checked
// by the observed orders at fixed steps, as above: ros3p and ros34pw2 3, rodas4 at least 4
// (against rodas4 at 1/3200, whose own error is |u(2 h) - u(h)| / 15). The test fails without the
// f_t term (rodas4 then 1.1, ros3p 2.4) or with every stage at the step's start (ros3p 2.0,
// ros34pw2 1.1, rodas4 1.0). And linear and end differ by far more than those errors (the start
// geometry reaches the result).
TEST(Turing, LinearGeometryInTimeKeepsTheOrders) {
  Tissue t0 = distorted_block(4, 4, 1, 0.1, 5);
  const Geometry g0 = geom(t0);
  Tissue t1 = t0;
  t1.X.row(0) *= 1.3;
  t1.X.row(2) *= 0.8;
  const Geometry g1 = geom(t1);
  const chem::StartGeometry start = chem::StartGeometry::of(t0, g0);
  auto run = [&](const char* integ, double dt, const char* geometry = "linear") {
    Tissue t = t1;
    chem::Params q = order_params(integ, dt);
    q.geometry = geometry;
    q.linear_tolerance = 1e-13;
    chem::Turing tur(q);
    tur.initialise(t, g0, 9);
    for (int j = 0; j < t.num_cells(); ++j) t.state.m(1, j) += 0.5 * g0.cell_volume[j];
    tur.set_adaptive_step(dt);
    tur.advance(t, g1, 1.0, &start);
    EXPECT_EQ(tur.linear_calls() + tur.end_calls(), std::string(geometry) == "linear" ? 1 : 0);
    EXPECT_EQ(tur.end_calls(), 0);
    return Eigen::MatrixXd(t.state.m);
  };
  const Eigen::MatrixXd ref = run("rodas4", 1.0 / 3200), ref2 = run("rodas4", 1.0 / 1600);
  const double e_ref = (ref2 - ref).norm() / 15;
  for (const OrderCase& c :
       {OrderCase{"ros3p", 0.02, 3}, OrderCase{"ros34pw2", 0.02, 3}, OrderCase{"rodas4", 0.02, 4, true}})
    check_observed_order(c, [&](const char* integ, double dt) { return run(integ, dt); }, ref, e_ref,
                         " (linear geometry)");
  EXPECT_GT((run("rodas4", 0.01, "end") - ref).norm(), 1e3 * e_ref + 1e3 * (run("rodas4", 0.01) - ref).norm());
}

// Pure transport ("diffusion" model) with the geometry linear in time conserves every species'
// total amount to round-off (the fluxes and their time derivative are antisymmetric per face).
// A start of another topology version (a reconnection within the interval) is matched through the
// cell pairs: with the same faces that gives the same areas, so the same bits as the direct path;
// a start of other cells is refused (the end geometry, counted).
TEST(Turing, LinearGeometryInTimeConservesAmounts) {
  Tissue t0 = distorted_block(4, 4, 1, 0.1, 5);
  const Geometry g0 = geom(t0);
  Tissue t = t0;
  t.X.row(0) *= 1.3;
  const Geometry g1 = geom(t);
  const chem::StartGeometry start = chem::StartGeometry::of(t0, g0);
  chem::Params q;
  q.model = "diffusion";
  q.init_mean = {{"u", 1.0}};
  q.integrator = "rodas4";
  q.geometry = "linear";
  q.dt = 0.05;
  q.linear_tolerance = 1e-13;  // the solves' residuals are the only non-conservative part
  chem::Turing tur(q);
  tur.initialise(t, g0, 3);
  const double total = t.state.m.sum();
  for (int k = 0; k < 4; ++k) tur.advance(t, g1, 0.25, &start);
  EXPECT_EQ(tur.linear_calls(), 4);
  EXPECT_NEAR(t.state.m.sum(), total, 1e-12 * total);
  Tissue ta = t, tb = t;
  chem::Turing ca(q), cb(q);
  ca.initialise(ta, g0, 3);
  cb.initialise(tb, g0, 3);
  chem::StartGeometry other = start;
  other.topology_version += 1;
  ca.advance(ta, g1, 0.25, &start);
  cb.advance(tb, g1, 0.25, &other);
  EXPECT_EQ(cb.linear_calls(), 1);
  EXPECT_TRUE(ta.state.m == tb.state.m);
  other.ids[0] += 1000;  // other cells
  cb.advance(tb, g1, 0.25, &other);
  EXPECT_EQ(cb.end_calls(), 1);
}

// The extreme case of docs/model.md §4: gamma = 100 from the paper's random start (rho_I uniform on
// [0, 0.2], so some cells start with almost no inhibitor). Reference: explicit Euler at
// dt = 5e-6 (below the reaction limit 1.4e-5 of this start); its own error is estimated by
// Richardson from the run at 1e-5 (first order: err(5e-6) ~ |u(1e-5) - u(5e-6)|). ROS2 must agree with the
// reference within three times that estimate, stay positive, and keep the pattern (max rho_A > 1.5, the
// uniform state is 1) where IMEX Euler at the paper's 5e-4 falls into the (0, 0) state.
TEST(Turing, StiffRandomStartAtGamma100) {
  Tissue t = Tissue::from_polys(build_vesicle(200, 1));
  const Geometry g = geom(t);
  auto run = [&](const char* integ, double dt) {
    chem::Params q;
    q.chi = 0.1;
    q.gamma = 100;
    q.integrator = integ;
    q.dt = dt;
    q.step_tolerance = 1e-5;
    chem::Turing tur(q);
    tur.initialise(t, g, 1);
    tur.advance(t, g, 0.3);
    Eigen::MatrixXd rho = t.state.m;
    for (int j = 0; j < t.num_cells(); ++j) rho.col(j) /= g.cell_volume[j];
    return rho;
  };
  // (Euler at 2e-5 is refused now: the reaction limit at this start is 1.4e-5.)
  const Eigen::MatrixXd ref = run("euler", 5e-6), coarse = run("euler", 1e-5);
  const double euler_err = (coarse - ref).cwiseAbs().maxCoeff();
  ASSERT_GT(ref.row(0).maxCoeff(), 1.5);  // the reference has a pattern
  const Eigen::MatrixXd ros = run("ros2", 0.05);
  EXPECT_LT((ros - ref).cwiseAbs().maxCoeff(), 3 * euler_err) << "Euler error estimate " << euler_err;
  EXPECT_GE(ros.minCoeff(), 0);
  EXPECT_GT(ros.row(0).maxCoeff(), 1.5);
  EXPECT_THROW(run("imex", 5e-4), SimulationError);  // refused (it used to collapse onto (0, 0))
  // the splitting scheme stays positive and finite even at a step 100x the explicit limit
  const Eigen::MatrixXd split = run("split", 0.03);
  EXPECT_TRUE(split.allFinite());
  EXPECT_GE(split.minCoeff(), 0);
}

// At long steps with a stiff transport (gamma = 100, steps up to 1, c gamma phi ~ 10^3)
// block-Jacobi BiCGSTAB stalls; ros2 then preconditions with a frozen incomplete LU, so the
// iterative choice reaches the same state as the direct one (both solve to 1e-12) without a
// cascade of rejected steps, and with far fewer factorisations than the direct one's one per step
// (the former fallback, the sparse LU refactored every step until the topology changed, made as
// many as steps).
TEST(Turing, Ros2IterativeSolverHandlesStiffTransport) {
  Tissue t0 = Tissue::from_polys(build_vesicle(100, 1));
  const Geometry g = geom(t0);
  struct Out {
    Eigen::MatrixXd m;
    long steps = 0, rejected = 0, factorizations = 0, iterations = 0;
  };
  auto run = [&](const char* solver) {
    Tissue t = t0;
    chem::Params q;
    q.chi = 0.1;
    q.gamma = 100;
    q.integrator = "ros2";
    q.linear_solver = solver;
    q.dt = 1.0;
    q.step_tolerance = 1e-3;
    chem::Turing tur(q);
    tur.initialise(t, g, 1);
    tur.advance(t, g, 0.2);  // through the fast start
    Out o;
    for (int k = 0; k < 3; ++k) {  // towards the steady pattern, steps growing to 1
      const auto st = tur.advance(t, g, 1.0);
      o.steps += st.steps;
      o.rejected += st.rejected_steps;
      o.factorizations += st.factorizations;
      o.iterations += st.solver_iterations;
    }
    o.m = t.state.m;
    return o;
  };
  const Out a = run("cg"), b = run("cholesky");
  EXPECT_LT((a.m - b.m).cwiseAbs().maxCoeff(), 1e-6 * b.m.cwiseAbs().maxCoeff());
  EXPECT_LE(a.rejected, b.rejected + 2);
  EXPECT_GT(a.factorizations, 0);  // the stiff path ran
  EXPECT_LE(2 * a.factorizations, a.steps + a.rejected);
}

// The stage solves stop at |r| <= eta |b| (turing.linear_tolerance; default 0.1 step_tolerance
// within [1e-12, 1e-6]). A stage residual eta |b| moves a stage by <~ cond(A) eta |U|, so the state
// moves by that order per step, far below what the step controller accepts (step_tolerance (|m| +
// v)). Checked on a 100-cell vesicle at gamma = 100 (ros34pw2, step_tolerance 1e-5, through the
// fast start): against eta = 1e-12, the default (1e-6) moves the state by less than 1e-3 of the
// integrator's own error scale (the difference to step_tolerance 1e-7; measured 6e-5 of it), and
// 1e-5 takes fewer iterations (the key reaches the solver) and stays below 0.1 of it. Above 1e-6
// the deviation no longer scales with eta: the controller's accept/reject decisions start to
// change (here 2e-2 of the step error at 1e-5, 6e-3 at 1e-4), hence the default's cap at 1e-6.
TEST(Turing, StageSolveToleranceIsFarBelowTheStepError) {
  Tissue t0 = Tissue::from_polys(build_vesicle(100, 1));
  const Geometry g = geom(t0);
  struct Out {
    Eigen::MatrixXd m;
    long iterations = 0;
  };
  auto run = [&](double step_tol, double eta) {
    Tissue t = t0;
    chem::Params q;
    q.chi = 0.01;
    q.gamma = 100;
    q.integrator = "ros34pw2";
    q.dt = 0.05;
    q.step_tolerance = step_tol;
    q.linear_tolerance = eta;
    chem::Turing tur(q);
    tur.initialise(t, g, 1);
    Out o;
    for (int k = 0; k < 4; ++k) o.iterations += tur.advance(t, g, 0.05).solver_iterations;
    o.m = t.state.m;
    return o;
  };
  chem::Params d;
  d.step_tolerance = 1e-5;
  EXPECT_EQ(d.stage_solve_tolerance(), 1e-6);
  d.step_tolerance = 1e-8;
  EXPECT_DOUBLE_EQ(d.stage_solve_tolerance(), 1e-9);
  d.step_tolerance = 1e10;  // controller off: still a tight solve
  EXPECT_EQ(d.stage_solve_tolerance(), 1e-6);
  d.step_tolerance = 1e-12;
  EXPECT_EQ(d.stage_solve_tolerance(), 1e-12);
  d.linear_tolerance = 1e-5;
  EXPECT_EQ(d.stage_solve_tolerance(), 1e-5);
  const Out ref = run(1e-5, 1e-12), def = run(1e-5, 0), loose = run(1e-5, 1e-5), fine = run(1e-7, 1e-12);
  const double step_error = (fine.m - ref.m).cwiseAbs().maxCoeff();
  ASSERT_GT(step_error, 0);
  EXPECT_LT((def.m - ref.m).cwiseAbs().maxCoeff(), 1e-3 * step_error);
  EXPECT_LT((loose.m - ref.m).cwiseAbs().maxCoeff(), 0.1 * step_error);
  EXPECT_LT(def.iterations, ref.iterations);
  EXPECT_LT(loose.iterations, def.iterations);
  std::printf("step error %.3g; eta 1e-6: %.3g, 1e-5: %.3g; iterations %ld, %ld, %ld\n", step_error,
              (def.m - ref.m).cwiseAbs().maxCoeff(), (loose.m - ref.m).cwiseAbs().maxCoeff(), ref.iterations,
              def.iterations, loose.iterations);
}

// Restart exactness of the ros2 solver state: everything the linear solves keep (the frozen ILU,
// the slow block-Jacobi mark) lives within one advance call, so a fresh Turing given only what a
// checkpoint carries (time, the controller's step) continues bit-identically, here on the stiff
// path where the ILU is live in both calls. (Error samples off: they leave the state unchanged
// but count their own iterations, and a fresh Turing samples at other steps.)
// (The order-3 Rosenbrock methods share this step loop and its factor state: the same check.)
static void continues_bit_identically(const char* integ) {
  Tissue t = Tissue::from_polys(build_vesicle(100, 1));
  const Geometry g = geom(t);
  chem::Params q;
  q.chi = 0.1;
  q.gamma = 100;
  q.integrator = integ;
  q.dt = 1.0;
  q.step_tolerance = 1e-3;
  q.error_every = 0;
  chem::Turing tur(q);
  tur.initialise(t, g, 1);
  tur.advance(t, g, 0.7);  // through the fast start
  const auto s1 = tur.advance(t, g, 0.5);
  Tissue b = t;
  const double time = tur.time(), h = tur.adaptive_step();
  const auto s2 = tur.advance(t, g, 0.5);
  chem::Turing fresh(q);
  fresh.set_time(time);
  fresh.set_adaptive_step(h);
  const auto s3 = fresh.advance(b, g, 0.5);
  EXPECT_GT(s1.factorizations, 0) << integ;
  EXPECT_GT(s2.factorizations, 0) << integ;
  EXPECT_EQ(s3.steps, s2.steps) << integ;
  EXPECT_EQ(s3.factorizations, s2.factorizations) << integ;
  EXPECT_EQ(s3.solver_iterations, s2.solver_iterations) << integ;
  EXPECT_TRUE(b.state.m == t.state.m) << integ << " " << (b.state.m - t.state.m).cwiseAbs().maxCoeff();
}
TEST(Turing, Ros2ContinuesBitIdenticallyInAFreshTuring) { continues_bit_identically("ros2"); }
TEST(Turing, Order3RosenbrockContinuesBitIdenticallyInAFreshTuring) {
  continues_bit_identically("ros3p");
  continues_bit_identically("ros34pw2");
  continues_bit_identically("rodas4");
}
