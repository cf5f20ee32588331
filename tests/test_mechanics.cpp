// Mechanics: exact gradients against finite differences, invariances, the friction solvers,
// the integrators and the blow-up detection (issue 3).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <random>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/mechanics/implicit.h"
#include "src/mechanics/mechanics.h"

using namespace tv;
using namespace tv::mech;

namespace {

void perturb(Tissue& t, double amplitude, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  for (int i = 0; i < t.X.size(); ++i) t.X.data()[i] += u(rng);
}

Tissue perturbed_block(int nx, int ny, int nz, double amplitude, unsigned seed) {
  Tissue t = Tissue::from_polys(build_block(nx, ny, nz));
  perturb(t, amplitude, seed);
  return t;
}

// v_eq spread around 1 so the volume term is far from its minimum.
void random_veq(Tissue& t, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.7, 1.3);
  for (auto& v : t.state.v_eq) v = u(rng);
}

// Central differences of the model energy, step h.
Eigen::Matrix3Xd fd_gradient(const EnergyModel& m, const Tissue& t, double h) {
  Positions X = t.X;
  Geometry g;
  Eigen::Matrix3Xd G(3, X.cols());
  for (int i = 0; i < X.cols(); ++i)
    for (int d = 0; d < 3; ++d) {
      const double x0 = X(d, i);
      X(d, i) = x0 + h;
      const double up = m.energy(t.topo, X, t.state.v_eq, g);
      X(d, i) = x0 - h;
      const double dn = m.energy(t.topo, X, t.state.v_eq, g);
      X(d, i) = x0;
      G(d, i) = (up - dn) / (2 * h);
    }
  return G;
}

// The side a of a cube (v0 = 1) at rest under E(a) = kv/2 (a^3 - 1)^2 + 6 kappa a^2 + 12 lambda a:
// Newton on dE/da = 3 kv a^2 (a^3 - 1) + 12 kappa a + 12 lambda = 0 from a = 1.
double cube_equilibrium(double kv, double kappa, double lambda) {
  double a = 1.0;
  for (int k = 0; k < 50; ++k) {
    const double f = kv * (a * a * a - 1.0) * 3 * a * a + 12 * kappa * a + 12 * lambda;
    const double df = kv * (15 * a * a * a * a - 6 * a) + 12 * kappa;
    a -= f / df;
  }
  return a;
}

// Relaxes a cube of side 1.2 (v_eq = 1) under p (line tension `lambda`) to rest and checks its
// volume and area against cube_equilibrium; returns its final geometry.
Geometry relaxed_cube(const Params& p, double lambda) {
  Tissue t = Tissue::from_polys(build_cube(1.2));
  t.state.v_eq[0] = 1.0;
  Mechanics mech(p);
  StepStats st;
  for (int k = 0; k < 60 && (k == 0 || st.max_speed > 1e-11); ++k) st = mech.advance(t, 1.0);
  EXPECT_LT(st.max_speed, 1e-11);
  const double a = cube_equilibrium(p.kv, p.kappa_s, lambda);
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  EXPECT_NEAR(g.cell_volume[0], a * a * a, 1e-9);
  EXPECT_NEAR(g.cell_area[0], 6 * a * a, 1e-9);
  return g;
}

// Relative error of the analytic gradient against central differences. With h = 1e-5 the
// truncation error is ~h^2 |U'''| ~ 1e-10 and the rounding error ~ eps |U| / h ~ 1e-10, both far
// below the 1e-6 the issue asks for.
double gradient_error(EnergyModel& m, const Tissue& t) {
  Geometry g;
  Eigen::Matrix3Xd G;
  m.energy_and_gradient(t.topo, t.X, t.state.v_eq, g, G);
  const Eigen::Matrix3Xd Gfd = fd_gradient(m, t, 1e-5);
  return (G - Gfd).norm() / Gfd.norm();
}

// A face term and an edge term written only in this test: adding a term needs no solver code.
class TestApicalTension final : public EnergyTerm {
 public:
  std::string name() const override { return "test_face_area"; }
  double energy(const TermContext& ctx) const override {
    double e = 0;
    for (int f = 0; f < ctx.c.num_faces; ++f) e += weight(f) * ctx.g.face_area[f] + 0.3 * ctx.g.face_volume[f];
    return e;
  }
  double accumulate(const TermContext& ctx, GeometryAdjoint& adj) const override {
    adj.use_face_terms();
    for (int f = 0; f < ctx.c.num_faces; ++f) {
      adj.d_face_area[f] += weight(f);
      adj.d_face_volume[f] += 0.3;
    }
    return energy(ctx);
  }
  static double weight(int f) { return 0.1 + 0.01 * (f % 7); }
};
class TestLineTension final : public EnergyTerm {
 public:
  std::string name() const override { return "test_line_tension"; }
  double energy(const TermContext& ctx) const override {
    double e = 0;
    for (int k = 0; k < ctx.c.num_edges(); ++k) e += 0.05 * (ctx.X.col(ctx.c.edge_a[k]) - ctx.X.col(ctx.c.edge_b[k])).norm();
    return e;
  }
  double accumulate(const TermContext& ctx, GeometryAdjoint& adj) const override {
    adj.use_vertex_terms();
    for (int k = 0; k < ctx.c.num_edges(); ++k) {
      const Vec3 d = ctx.X.col(ctx.c.edge_a[k]) - ctx.X.col(ctx.c.edge_b[k]);
      adj.d_X.col(ctx.c.edge_a[k]) += 0.05 * d.normalized();
      adj.d_X.col(ctx.c.edge_b[k]) -= 0.05 * d.normalized();
    }
    return energy(ctx);
  }
};

EnergyModel single(std::unique_ptr<EnergyTerm> t) {
  EnergyModel m;
  m.add(std::move(t));
  return m;
}

}  // namespace

TEST(Mechanics, ValidateNamesTheKey) {
  Params p;
  p.kv = -1;
  try {
    validate(p);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "mechanics.kv must be > 0 (got -1)");
  }
  p = Params{};
  p.solver = "cholesky";
  EXPECT_THROW(validate(p), InvalidInput);
  p = Params{};
  p.integrator = "leapfrog";
  EXPECT_THROW(validate(p), InvalidInput);
  p = Params{};
  p.dt = 0;
  EXPECT_THROW(validate(p), InvalidInput);
  EXPECT_NO_THROW(validate(Params{}));
}

TEST(Mechanics, ForwardPassMatchesGeometryModule) {
  Tissue t = perturbed_block(3, 2, 2, 0.12, 1);
  Geometry a, b;
  compute_geometry(t.topo, t.X, a);
  compute_mechanics_geometry(t.topo, t.X, b);
  EXPECT_LT((a.face_centre - b.face_centre).norm(), 1e-13);
  EXPECT_LT((a.face_area - b.face_area).norm(), 1e-13);
  EXPECT_LT((a.face_volume - b.face_volume).norm(), 1e-13);
  EXPECT_LT((a.cell_volume - b.cell_volume).norm(), 1e-13);
  EXPECT_LT((a.cell_area - b.cell_area).norm(), 1e-13);
  EXPECT_LT((a.face_vector - b.face_vector).norm(), 1e-13);
  EXPECT_TRUE((a.face_centre.array() == b.face_centre.array()).all());
  EXPECT_TRUE((a.face_vector.array() == b.face_vector.array()).all());
  EXPECT_TRUE((a.face_area.array() == b.face_area.array()).all());
  EXPECT_TRUE((a.face_volume.array() == b.face_volume.array()).all());
  EXPECT_TRUE((a.cell_volume.array() == b.cell_volume.array()).all());
  EXPECT_TRUE((a.cell_area.array() == b.cell_area.array()).all());
}

TEST(Mechanics, GradientOfEachTermMatchesFiniteDifferences) {
  for (unsigned seed : {1u, 2u, 3u}) {
    Tissue t = perturbed_block(3, 2, 2, 0.15, seed);
    random_veq(t, seed + 10);
    auto vol = single(std::make_unique<VolumeElasticity>(10.0));
    auto surf = single(std::make_unique<SurfaceTension>(0.2));
    EXPECT_LT(gradient_error(vol, t), 1e-6) << "seed " << seed;
    EXPECT_LT(gradient_error(surf, t), 1e-6) << "seed " << seed;
    Params p;
    auto sum = make_model(p);
    EXPECT_LT(gradient_error(*sum, t), 1e-6) << "seed " << seed;
  }
  // Single polyhedra with non-planar perturbed faces of 4, 6 and n sides.
  for (const PolyTissue& poly : {build_truncated_octahedron(0.6), build_prism(7, 0.8, 1.1)}) {
    Tissue t = Tissue::from_polys(poly);
    perturb(t, 0.08, 7);
    auto m = make_model(Params{});
    EXPECT_LT(gradient_error(*m, t), 1e-6);
  }
}

TEST(Mechanics, NewTermsNeedNoSolverCode) {
  Tissue t = perturbed_block(2, 2, 2, 0.1, 4);
  auto m = make_model(Params{});
  m->add(std::make_unique<TestApicalTension>());
  m->add(std::make_unique<TestLineTension>());
  EXPECT_LT(gradient_error(*m, t), 1e-6);
  // ... and the dynamics run with the extended model unchanged.
  Params p;
  Mechanics mech(p);
  mech.model().add(std::make_unique<TestLineTension>());
  EXPECT_NO_THROW(mech.advance(t, 0.05));
}

TEST(Mechanics, CellVolumeGradientsMatchFiniteDifferences) {
  Tissue t = perturbed_block(2, 2, 1, 0.1, 5);
  Geometry g;
  compute_mechanics_geometry(t.topo, t.X, g);
  Eigen::Matrix3Xd vg;
  cell_volume_gradients(t.topo, t.X, g, vg);
  const double h = 1e-6;
  for (int j = 0; j < t.num_cells(); ++j)
    for (int p = t.topo.cellv_ptr[j]; p < t.topo.cellv_ptr[j + 1]; ++p)
      for (int d = 0; d < 3; ++d) {
        Positions X = t.X;
        X(d, t.topo.cellv_idx[p]) += h;
        Geometry gu, gd;
        compute_mechanics_geometry(t.topo, X, gu);
        X(d, t.topo.cellv_idx[p]) -= 2 * h;
        compute_mechanics_geometry(t.topo, X, gd);
        EXPECT_NEAR(vg(d, p), (gu.cell_volume[j] - gd.cell_volume[j]) / (2 * h), 1e-8);
      }
}

TEST(Mechanics, RigidMotionInvarianceZeroNetForceAndTorque) {
  Tissue t = perturbed_block(3, 2, 2, 0.12, 8);
  random_veq(t, 9);
  auto m = make_model(Params{});
  Geometry g;
  Eigen::Matrix3Xd G, G2;
  const double U = m->energy_and_gradient(t.topo, t.X, t.state.v_eq, g, G);
  // Internal forces: zero net force and zero net torque.
  Vec3 f = Vec3::Zero(), tq = Vec3::Zero();
  for (int i = 0; i < t.num_vertices(); ++i) {
    f += G.col(i);
    tq += t.X.col(i).cross(G.col(i));
  }
  EXPECT_LT(f.norm(), 1e-12 * G.norm());
  EXPECT_LT(tq.norm(), 1e-12 * G.norm() * t.X.norm());
  // Energy invariant, gradient rotates with the tissue.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  Tissue r = t;
  r.X = (R * t.X).colwise() + Vec3(3, -1, 2);
  const double U2 = m->energy_and_gradient(r.topo, r.X, r.state.v_eq, g, G2);
  EXPECT_NEAR(U2, U, 1e-12 * std::abs(U));
  EXPECT_LT((G2 - R * G).norm(), 1e-11 * G.norm());
  // Velocities rotate too (the friction operator is rotation-equivariant).
  Mechanics mech(Params{});
  Eigen::Matrix3Xd V, V2;
  mech.velocity(t, t.X, V);
  Mechanics mech2(Params{});
  mech2.velocity(r, r.X, V2);
  EXPECT_LT((V2 - R * V).norm(), 1e-10 * V.norm());
}

TEST(Mechanics, FrictionMatrixIsSymmetricPsdWithTranslationNullSpace) {
  Tissue t = perturbed_block(3, 2, 1, 0.0, 1);
  FrictionOperator op;
  op.build(t.topo, 0.25);
  const Eigen::MatrixXd M = Eigen::MatrixXd(op.assemble());
  EXPECT_LT((M - M.transpose()).norm(), 1e-15);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M);
  EXPECT_GT(es.eigenvalues()[0], -1e-12);
  EXPECT_LT(std::abs(es.eigenvalues()[0]), 1e-12);
  EXPECT_GT(es.eigenvalues()[1], 1e-6);  // one connected tissue: a one-dimensional null space
  EXPECT_LT((M * Eigen::VectorXd::Ones(M.rows())).norm(), 1e-13);
  // The matrix-free product equals the assembled matrix.
  Eigen::Matrix3Xd V = Eigen::Matrix3Xd::Random(3, t.num_vertices()), Y;
  op.apply(V, Y);
  EXPECT_LT((Y - (M * V.transpose()).transpose()).norm(), 1e-13 * Y.norm());
  // Eq (4): eta_i (v_i - V_f,i) is the row of M.
  Eigen::Matrix3Xd Vf;
  op.neighbour_velocity(V, Vf);
  for (int i = 0; i < t.num_vertices(); ++i)
    EXPECT_LT((0.25 * t.topo.vertex_cell_count[i] * (V.col(i) - Vf.col(i)) - Y.col(i)).norm(), 1e-13);
}

TEST(Mechanics, DirectSolveSatisfiesTheSystemInItsGauge) {
  Tissue t = perturbed_block(3, 2, 2, 0.1, 11);
  random_veq(t, 12);
  // Two separate tissues in one network: one gauge per connected tissue.
  PolyTissue two = build_block(2, 1, 1);
  PolyTissue other = build_block(1, 1, 2);
  const int off = static_cast<int>(two.points.size());
  for (auto p : other.points) two.points.push_back(p + Vec3(5, 0, 0));
  for (auto cell : other.cells) {
    for (auto& face : cell)
      for (int& v : face) v += off;
    two.cells.push_back(cell);
  }
  two.kinds.clear();
  Tissue t2 = Tissue::from_polys(two);
  perturb(t2, 0.1, 3);
  for (Tissue* tp : {&t, &t2}) {
    FrictionOperator op;
    op.build(tp->topo, 0.25);
    DirectFrictionSolver ds;
    ds.topology_changed(op);
    VertexLdltFrictionSolver vs;
    vs.topology_changed(op);
    auto m = make_model(Params{});
    Geometry g;
    Eigen::Matrix3Xd G, V, V2, MV;
    m->energy_and_gradient(tp->topo, tp->X, tp->state.v_eq, g, G);
    const Eigen::Matrix3Xd F = -G;
    ds.solve(op, F, V);
    op.apply(V, MV);
    EXPECT_LT((MV - F).norm(), 1e-10 * F.norm());
    // The cell-Schur route and the vertex-level LDL^T give the same velocities.
    vs.solve(op, F, V2);
    EXPECT_LT((V2 - V).norm(), 1e-10 * V.norm());
    // Zero friction-weighted mean velocity per connected tissue.
    std::vector<Vec3> s(op.num_components(), Vec3::Zero());
    for (int i = 0; i < tp->num_vertices(); ++i) s[op.component()[i]] += tp->topo.vertex_cell_count[i] * V.col(i);
    for (const Vec3& x : s) EXPECT_LT(x.norm(), 1e-12 * V.norm() * tp->num_vertices());
  }
  FrictionOperator op2;
  op2.build(t2.topo, 0.25);
  EXPECT_EQ(op2.num_components(), 2);
}

// The connected tissues of the friction operator join cells through shared vertices, not only
// through shared faces (FrictionOperator::build takes the faces' union-find first and falls back
// to the vertices' when the faces leave more than one set): two cubes that touch at one corner
// are one tissue (one gauge), two apart are two.
TEST(Mechanics, FrictionComponentsJoinCellsTouchingAtAVertex) {
  for (const double gap : {0.0, 1.0}) {
    PolyTissue two = build_cube(1.0);
    const PolyTissue other = build_cube(1.0);
    auto corner = [](const PolyTissue& t, bool high) {  // the point with the largest / smallest x + y + z
      int best = 0;
      for (int v = 1; v < static_cast<int>(t.points.size()); ++v)
        if (high ? t.points[v].sum() > t.points[best].sum() : t.points[v].sum() < t.points[best].sum()) best = v;
      return best;
    };
    const Vec3 shift = two.points[corner(two, true)] - other.points[corner(other, false)] + Vec3::Constant(gap);
    const int shared = corner(two, true), low = corner(other, false);
    std::vector<int> id(other.points.size());
    for (int v = 0; v < static_cast<int>(other.points.size()); ++v) {
      if (gap == 0.0 && v == low) {
        id[v] = shared;
        continue;
      }
      id[v] = static_cast<int>(two.points.size());
      two.points.push_back(other.points[v] + shift);
    }
    auto cell = other.cells[0];
    for (auto& face : cell)
      for (int& v : face) v = id[v];
    two.cells.push_back(cell);
    two.kinds.clear();
    const Compiled c = compile_polys(two);
    ASSERT_EQ(c.num_cells, 2);
    ASSERT_EQ(c.num_vertices, gap == 0.0 ? 15 : 16);
    FrictionOperator op;
    op.build(c, 1.0);
    EXPECT_EQ(op.num_components(), gap == 0.0 ? 1 : 2) << "gap " << gap;
  }
}

// Both solvers give the same velocities. The iteration's residual r (mean |r_i| < E_th) bounds
// its error e = -(D^-1 M)^-1 r: ||e||_2 <= sqrt(N_max/N_min) ||r||_2 / lambda_2(D^-1 M), and
// ||r||_2 <= n E_th. lambda_2 is computed here densely.
TEST(Mechanics, IterativeAndDirectSolversAgree) {
  Tissue t = perturbed_block(3, 2, 2, 0.1, 13);
  random_veq(t, 14);
  FrictionOperator op;
  op.build(t.topo, 0.25);
  const int n = t.num_vertices();
  const Eigen::MatrixXd M = Eigen::MatrixXd(op.assemble());
  Eigen::VectorXd dm(n);
  int nmin = 99, nmax = 0;
  for (int i = 0; i < n; ++i) {
    const int N = t.topo.vertex_cell_count[i];
    dm[i] = 1.0 / std::sqrt(0.25 * N);
    nmin = std::min(nmin, N);
    nmax = std::max(nmax, N);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(dm.asDiagonal() * M * dm.asDiagonal());
  const double lambda2 = es.eigenvalues()[1];
  auto m = make_model(Params{});
  Geometry g;
  Eigen::Matrix3Xd G, Vd, Vi;
  m->energy_and_gradient(t.topo, t.X, t.state.v_eq, g, G);
  const Eigen::Matrix3Xd F = -G;
  DirectFrictionSolver ds;
  ds.topology_changed(op);
  ds.solve(op, F, Vd);
  for (double eth : {1e-5, 1e-10}) {
    IterativeFrictionSolver is(eth, 1000000);
    Vi.setZero(3, n);
    const int iters = is.solve(op, F, Vi);
    EXPECT_GT(iters, 1);
    EXPECT_LT(is.last_residual(), eth);
    const double bound = std::sqrt(double(nmax) / nmin) * n * eth / lambda2;
    EXPECT_LT((Vi - Vd).norm(), bound) << "E_th " << eth;
    // The mean per-vertex difference, the quantity E_th is stated in.
    EXPECT_LT((Vi - Vd).colwise().norm().mean(), std::sqrt(double(nmax) / nmin) * eth / lambda2);
  }
}

TEST(Mechanics, SingleCubeRelaxesToTheAnalyticEquilibrium) {
  // E(a) = kv/2 (a^3/v0 - 1)^2 + 6 kappa a^2; the cube keeps its shape by symmetry, so
  // dE/da = 0: kv (v/v0 - 1)/v0 = -(2/3) kappa s / v with s = 6 a^2, v = a^3.
  Params p;
  p.kv = 10;
  p.kappa_s = 0.2;
  const Geometry g = relaxed_cube(p, 0);
  // The general condition from the final surface.
  EXPECT_NEAR(p.kv * (g.cell_volume[0] - 1.0), -(2.0 / 3.0) * p.kappa_s * g.cell_area[0] / g.cell_volume[0], 1e-9);
}

TEST(Mechanics, EnergyDecreasesMonotonicallyAndNoDrift) {
  for (const char* solver : {"direct", "iterative"}) {
    Tissue t = perturbed_block(3, 2, 2, 0.1, 21);
    random_veq(t, 22);
    Params p;
    p.solver = solver;
    p.tolerance = 1e-9;
    Mechanics mech(p);
    auto weighted_centre = [&]() {
      Vec3 s = Vec3::Zero();
      double w = 0;
      for (int i = 0; i < t.num_vertices(); ++i) {
        s += t.topo.vertex_cell_count[i] * t.X.col(i);
        w += t.topo.vertex_cell_count[i];
      }
      return Vec3(s / w);
    };
    const Vec3 c0 = weighted_centre();
    double U = mech.energy(t);
    for (int k = 0; k < 100; ++k) {
      const StepStats st = mech.advance(t, p.dt);
      EXPECT_LE(st.energy, U + 1e-14 * std::abs(U)) << solver << " step " << k;
      U = st.energy;
    }
    // The gauge keeps sum_i N_i r_i fixed (the iterative solve shifts its result into the gauge).
    EXPECT_LT((weighted_centre() - c0).norm(), 1e-12) << solver;
  }
}

// Steady state with every integrator. A perturbed 4x3x2 block (24 cells) stands in for the
// 200-cell vesicle so the test stays fast under ASan; the relaxation stops when max speed < 1e-6.
// All three must reach the same minimum energy.
TEST(Mechanics, RelaxesToSteadyStateWithEveryIntegrator) {
  double U_ref = NAN;
  for (const char* integ : {"euler", "rk", "implicit"}) {
    Tissue t = perturbed_block(4, 3, 2, 0.05, 31);
    Params p;
    p.integrator = integ;
    // Euler at 0.02: below its estimated stability limit (~0.033 here).
    p.dt = std::string(integ) == "implicit" ? 0.05 : 0.02;
    // rk controls the displacement error per step, so near rest its step hovers at the
    // stability boundary (~0.04 here) with speed noise ~ tolerance / dt: 1e-8 keeps it < 1e-6.
    p.tolerance = 1e-8;
    Mechanics mech(p);
    StepStats st;
    double time = 0;
    for (; time < 400 && (time == 0 || st.max_speed >= 1e-6); time += 1.0) st = mech.advance(t, 1.0);
    EXPECT_LT(st.max_speed, 1e-6) << integ << " at t = " << time;
    if (std::isnan(U_ref)) U_ref = st.energy;
    EXPECT_NEAR(st.energy, U_ref, 1e-6 * std::abs(U_ref)) << integ;
  }
}

// While v_eq changes between calls (growth), the euler step skips the velocity at the end of a
// call (the next call needs it at the new v_eq anyway; StepEnv::may_skip_last_velocity): the
// positions and energies are bit for bit those of a Mechanics that evaluates everything (a fresh
// one per call: no cache, so it never skips), max_speed says "not evaluated" (NaN), and a
// checkpoint taken with v_eq unchanged still carries the cached velocity, computed on demand,
// equal to a direct evaluation.
TEST(Mechanics, EulerSkipsTheEndVelocityWhileVeqMovesWithTheSameNumbers) {
  Tissue t1 = perturbed_block(3, 3, 2, 0.05, 17);
  random_veq(t1, 4);
  Tissue t2 = t1;
  Params p;
  p.dt = 0.01;
  Mechanics m1(p);
  int skipped = 0;
  for (int call = 0; call < 6; ++call) {
    const StepStats s1 = m1.advance(t1, 0.03);
    Mechanics fresh(p);
    const StepStats s2 = fresh.advance(t2, 0.03);
    ASSERT_TRUE(t1.X == t2.X) << "call " << call;
    EXPECT_EQ(s1.energy, s2.energy) << "call " << call;
    EXPECT_FALSE(std::isnan(s2.max_speed));
    skipped += std::isnan(s1.max_speed);
    EXPECT_EQ(std::isnan(s1.max_speed), call > 0) << "call " << call;  // the first call has no earlier v_eq
    for (auto* t : {&t1, &t2})
      for (auto& v : t->state.v_eq) v *= 1.01;
  }
  EXPECT_EQ(skipped, 5);
  // v_eq now unchanged since the last call ended: the checkpoint's cached velocity
  m1.advance(t1, 0.03);
  {
    Mechanics fresh(p);
    fresh.advance(t2, 0.03);
  }
  ASSERT_TRUE(t1.X == t2.X);
  StateMap st;
  m1.save_state(t1, st);
  Eigen::Matrix3Xd cached, direct;
  ASSERT_TRUE(state::get(st, "mechanics.cached_V", cached, t1.num_vertices()));
  Mechanics m3(p);
  m3.velocity(t1, t1.X, direct);
  EXPECT_TRUE(cached == direct);
  // and the next call from it goes on as the fresh one does
  m1.advance(t1, 0.03);
  Mechanics fresh(p);
  fresh.advance(t2, 0.03);
  EXPECT_TRUE(t1.X == t2.X);
}

// A reconnection at a threshold crossing on a call's last step while v_eq moves takes the energy
// only and leaves the friction factor's refresh for later: the division that follows in the same
// coupling step (one refactorisation for both changes), or the next call's first solve. The
// reference m2 is refreshed in full at once (topology_changed), as every such reconnection was
// before. With fresh orderings off the positions and
// the kept orders are the same bits; with the default fill rule (a fresh ordering once the factor
// grew 1.2x per cell) a merged refresh checks that rule once instead of twice, so a fresh ordering
// may come one change later: the same up to round-off (docs/performance.md).
TEST(Mechanics, ReconnectionAtACallsEndDefersTheFactorWithTheSameNumbers) {
  for (const double fill : {1e300, 1.2}) {
    Tissue t1 = Tissue::from_polys(build_vesicle(60, 9));
    random_veq(t1, 5);
    Tissue t2 = t1;
    Params p;
    p.dt = 0.005;
    p.fresh_order_fill = fill;
    topo::ReconnectionParams rp;
    {  // a threshold among the short edges, so that edges cross it as the cells move
      std::vector<double> len;
      for (std::size_t e = 0; e < t1.topo.edge_a.size(); ++e)
        len.push_back((t1.X.col(t1.topo.edge_a[e]) - t1.X.col(t1.topo.edge_b[e])).norm());
      std::sort(len.begin(), len.end());
      rp.dl_th = len[len.size() / 20];
    }
    p.reconnect = rp;
    Mechanics m1(p), m2(p);
    const topo::DivisionParams dp;
    int deferred = 0, merged = 0, settled = 0;
    double max_diff = 0;
    for (int call = 0; call < 80; ++call) {
      m1.advance(t1, p.dt);  // one euler step: a crossing's reconnection is at the call's end
      m2.advance(t2, p.dt);
      const bool pending = m1.friction_refresh_pending();
      deferred += pending;
      ASSERT_EQ(m2.friction_refresh_pending(), pending) << "call " << call;
      if (pending) m2.topology_changed(t2);  // the reference: refreshed at once, in full
      EXPECT_FALSE(m2.friction_refresh_pending());
      ASSERT_EQ(t1.topology_version, t2.topology_version) << "call " << call;
      max_diff = std::max(max_diff, (t1.X - t2.X).cwiseAbs().maxCoeff());
      if (fill > 1e100) {
        ASSERT_TRUE(t1.X == t2.X) << "call " << call;
      }
      if (call % 3 == 0) {  // a division in the same coupling step, then the modules are told
        int big = 0;
        for (int j = 1; j < t1.num_cells(); ++j)
          if (t1.state.v_eq[j] > t1.state.v_eq[big]) big = j;
        topo::OpStats s1, s2;
        ASSERT_TRUE(topo::divide_cell(t1, big, 0.0, dp, s1));
        ASSERT_TRUE(topo::divide_cell(t2, big, 0.0, dp, s2));
        m1.topology_changed(t1);
        m2.topology_changed(t2);
        EXPECT_FALSE(m1.friction_refresh_pending());
        merged += pending;
      } else {
        settled += pending;
      }
      for (auto* t : {&t1, &t2})
        for (auto& v : t->state.v_eq) v *= 1.002;
    }
    EXPECT_GT(merged, 2) << "fill " << fill << ": deferred refreshes merged into a division";
    EXPECT_GT(settled, 2) << "fill " << fill << ": deferred refreshes settled by the next call";
    EXPECT_EQ(deferred, merged + settled);
    EXPECT_LT(max_diff, 1e-12) << "fill " << fill;
    if (fill > 1e100) {
      StateMap s1, s2;
      m1.save_state(t1, s1);
      m2.save_state(t2, s2);
      EXPECT_EQ(s1.at("mechanics.friction_order"), s2.at("mechanics.friction_order"));
    }
  }
}

TEST(Mechanics, StiffCasesEulerStoppedImplicitCompletes) {
  for (double kv : {10.0, 1000.0, 1e5}) {
    Tissue t0 = perturbed_block(3, 2, 1, 0.05, 41);
    random_veq(t0, 42);
    Params p;
    p.kv = kv;
    p.dt = 0.005;
    {
      Tissue t = t0;
      Mechanics mech(p);
      const double lim = mech.explicit_stability_limit(t);
      if (p.dt < 0.5 * lim) {
        EXPECT_NO_THROW(mech.advance(t, 0.5)) << "kv " << kv;
      } else {
        const Positions X_before = t.X;
        try {
          mech.advance(t, 0.5);
          FAIL() << "explicit Euler past its limit was not stopped, kv " << kv;
        } catch (const SimulationError& e) {
          const std::string msg = e.what();
          EXPECT_NE(msg.find("step "), std::string::npos) << msg;
          EXPECT_NE(msg.find("t = "), std::string::npos) << msg;
          EXPECT_NE(msg.find("cell "), std::string::npos) << msg;
          EXPECT_NE(msg.find("exceeds the explicit stability limit"), std::string::npos) << msg;
        }
        EXPECT_TRUE(t.X.allFinite());  // left at the last valid state
      }
    }
    {
      Tissue t = t0;
      p.integrator = "implicit";
      Mechanics mech(p);
      StepStats st;
      EXPECT_NO_THROW(st = mech.advance(t, 0.5)) << "kv " << kv;
      EXPECT_GE(st.steps, 100);
      Geometry g;
      compute_geometry(t.topo, t.X, g);
      for (int j = 0; j < t.num_cells(); ++j) EXPECT_GT(g.cell_volume[j], 0.5 * t.state.v_eq[j]);
    }
  }
}

TEST(Mechanics, StabilityLimitEstimateSeparatesStableFromUnstable) {
  Tissue t0 = perturbed_block(3, 2, 1, 0.05, 51);
  Params p;
  p.kv = 1000;
  Mechanics probe(p);
  const double lim = probe.explicit_stability_limit(t0);
  EXPECT_GT(lim, 0);
  EXPECT_LT(lim, 0.1);
  p.dt = 0.7 * lim;
  {
    Tissue t = t0;
    Mechanics mech(p);
    EXPECT_NO_THROW(mech.advance(t, 300 * p.dt));
  }
  p.dt = 1.5 * lim;
  {
    Tissue t = t0;
    Mechanics mech(p);
    EXPECT_THROW(mech.advance(t, 300 * p.dt), SimulationError);
  }
}

TEST(Mechanics, NonFiniteInputAndInversionAreReported) {
  Tissue t = perturbed_block(2, 2, 1, 0.05, 61);
  Mechanics mech(Params{});
  Tissue bad = t;
  bad.X(1, 3) = NAN;
  EXPECT_THROW(mech.advance(bad, 0.01), SimulationError);
  // A huge step with the energy check off: the inversion (or non-finite) check must fire.
  Params p;
  p.kv = 1e5;
  p.dt = 1.0;
  p.check_energy = false;
  Mechanics wild(p);
  Tissue w = t;
  const Positions X0 = w.X;
  try {
    wild.advance(w, 10.0);
    FAIL() << "no error";
  } catch (const SimulationError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cell "), std::string::npos) << msg;
    EXPECT_TRUE(msg.find("inverted") != std::string::npos || msg.find("non-finite") != std::string::npos ||
                msg.find("collapsed") != std::string::npos)
        << msg;
  }
  EXPECT_EQ(w.X, X0);  // failed on the first step: positions untouched
}

// The Woodbury form of the linearly implicit step against the dense 3#V system
// (M (x) I3 / h + sum_j w_j g_j g_j^T) dX = F, solved by a rank-revealing decomposition and
// put in the same gauge.
TEST(Mechanics, LinearlyImplicitSystemMatchesDenseSolve) {
  Tissue t = perturbed_block(3, 2, 1, 0.1, 71);
  random_veq(t, 72);
  FrictionOperator op;
  op.build(t.topo, 0.25);
  Params p;
  p.kv = 1000;
  auto m = make_model(p);
  Geometry g;
  Eigen::Matrix3Xd G, vg, dX;
  m->energy_and_gradient(t.topo, t.X, t.state.v_eq, g, G);
  Eigen::Matrix3Xd F = -G;
  Eigen::VectorXd w;
  m->volume_stiffness(t.topo, t.X, t.state.v_eq, g, w);
  cell_volume_gradients(t.topo, t.X, g, vg);
  const double h = 0.05;
  LinearlyImplicitSystem sys;
  sys.topology_changed(op);
  ASSERT_TRUE(sys.solve(op, vg, w, h, F, dX));
  const int n = t.num_vertices();
  const Eigen::MatrixXd M = Eigen::MatrixXd(op.assemble());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k)
      for (int d = 0; d < 3; ++d) A(3 * i + d, 3 * k + d) = M(i, k) / h;
  for (int j = 0; j < t.num_cells(); ++j) {
    Eigen::VectorXd gj = Eigen::VectorXd::Zero(3 * n);
    for (int q = t.topo.cellv_ptr[j]; q < t.topo.cellv_ptr[j + 1]; ++q)
      gj.segment<3>(3 * t.topo.cellv_idx[q]) = vg.col(q);
    A += w[j] * gj * gj.transpose();
  }
  op.project_force(F);
  Eigen::VectorXd f = Eigen::Map<Eigen::VectorXd>(F.data(), 3 * n);
  Eigen::VectorXd x = A.completeOrthogonalDecomposition().solve(f);
  Eigen::Matrix3Xd dense = Eigen::Map<Eigen::Matrix3Xd>(x.data(), 3, n);
  op.fix_gauge(dense);
  EXPECT_LT((dense - dX).norm(), 1e-9 * dense.norm());
  EXPECT_LT((A * Eigen::Map<Eigen::VectorXd>(dX.data(), 3 * n) - f).norm(), 1e-9 * f.norm());
}

// A vesicle relaxes to a steady state (max speed < 1e-6) with every integrator, and all reach
// the same minimum. 200 cells in optimised builds; 16 in Debug/sanitizer builds (ASan at -O0 makes
// even 40 cells take minutes). The vesicle is first relaxed (implicit, large steps), then perturbed
// by 2e-4 so that each integrator's run starts from the same nearby state.
#if defined(__SANITIZE_ADDRESS__) || !defined(NDEBUG)
constexpr int kVesicleCells = 16;
#else
constexpr int kVesicleCells = 200;
#endif
TEST(Mechanics, VesicleRelaxesToSteadyStateWithEveryIntegrator) {
  Tissue t0 = Tissue::from_polys(build_vesicle(kVesicleCells, 1));
  double U0 = 0;
  {
    Params q;
    q.integrator = "implicit";
    q.dt = 0.2;
    Mechanics m0(q);
    StepStats s0;
    for (int k = 0; k < 400 && (k == 0 || s0.max_speed > 1e-9); ++k) s0 = m0.advance(t0, 2.0);
    ASSERT_LT(s0.max_speed, 1e-9);
    U0 = s0.energy;
  }
  perturb(t0, 2e-4, 5);
  for (const char* integ : {"euler", "rk", "implicit"}) {
    Tissue t = t0;
    Params p;
    p.integrator = integ;
    const std::string name = integ;
    p.dt = name == "implicit" ? 0.1 : 0.02;  // Euler at 0.02: below its limit (~0.046, estimated)
    p.rk_tolerance = 1e-8;                  // speed noise ~ tol / dt_stab ~ 2e-7
    Mechanics mech(p);
    StepStats st;
    double time = 0;
    for (; time < 300 && (time == 0 || st.max_speed >= 1e-6); time += 1.0) st = mech.advance(t, 1.0);
    EXPECT_LT(st.max_speed, 1e-6) << integ << " at t = " << time;
    EXPECT_NEAR(st.energy, U0, 1e-9 * U0) << integ;
  }
}

// The registered line-tension term (src/mechanics/line_tension.cpp), selected through
// Params::terms as a scene's mechanics.line_tension does.
namespace {
Params with_line_tension(double lambda) {
  Params p;
  p.terms["line_tension"] = lambda;
  return p;
}
bool has_term(const EnergyModel& m, const std::string& name) {
  for (const auto& term : m.terms())
    if (term->name() == name) return true;
  return false;
}
}  // namespace

TEST(LineTension, OffByDefaultOnWhenSet) {
  EXPECT_FALSE(has_term(*make_model(Params{}), "line_tension"));
  EXPECT_FALSE(has_term(*make_model(with_line_tension(0)), "line_tension"));
  EXPECT_TRUE(has_term(*make_model(with_line_tension(0.3)), "line_tension"));
  Params bad = with_line_tension(-1);
  try {
    validate(bad);
    FAIL() << "a negative line tension was accepted";
  } catch (const tv::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("mechanics.line_tension must be >= 0"), std::string::npos) << e.what();
  }
  Params unknown;
  unknown.terms["no_such_term_key"] = 1;
  EXPECT_THROW(validate(unknown), tv::InvalidInput);
}

TEST(LineTension, EnergyIsLambdaTimesTotalEdgeLength) {
  // Truncated octahedron of edge a: 36 edges, so the term adds exactly 36 a Lambda.
  const double a = 0.7, lambda = 0.3;
  Tissue t = Tissue::from_polys(build_truncated_octahedron(a));
  Geometry g;
  const double U0 = make_model(Params{})->energy(t.topo, t.X, t.state.v_eq, g);
  const double U1 = make_model(with_line_tension(lambda))->energy(t.topo, t.X, t.state.v_eq, g);
  ASSERT_EQ(t.topo.num_edges(), 36);
  EXPECT_NEAR(U1 - U0, 36 * a * lambda, 1e-12);
}

TEST(LineTension, GradientMatchesFiniteDifferences) {
  for (unsigned seed : {3u, 4u}) {
    Tissue t = perturbed_block(2, 2, 2, 0.1, seed);
    random_veq(t, seed + 10);
    EXPECT_LT(gradient_error(*make_model(with_line_tension(0.25)), t), 1e-6) << "seed " << seed;
    // the term's own share of the gradient is the analytic Lambda (x_a - x_b) / l per edge
    auto alone = make_model(with_line_tension(0.25));
    auto base = make_model(Params{});
    Geometry g;
    Eigen::Matrix3Xd G1, G0;
    alone->energy_and_gradient(t.topo, t.X, t.state.v_eq, g, G1);
    base->energy_and_gradient(t.topo, t.X, t.state.v_eq, g, G0);
    Eigen::Matrix3Xd Gl = Eigen::Matrix3Xd::Zero(3, t.num_vertices());
    for (int k = 0; k < t.topo.num_edges(); ++k) {
      const Vec3 d = t.X.col(t.topo.edge_a[k]) - t.X.col(t.topo.edge_b[k]);
      Gl.col(t.topo.edge_a[k]) += 0.25 * d.normalized();
      Gl.col(t.topo.edge_b[k]) -= 0.25 * d.normalized();
    }
    EXPECT_LT((G1 - G0 - Gl).norm(), 1e-12 * (G0.norm() + Gl.norm()));
  }
}

TEST(LineTension, CubeRelaxesToTheAnalyticEquilibrium) {
  // E(a) = kv/2 (a^3 - 1)^2 + 6 kappa a^2 + 12 Lambda a (12 edges of length a, v0 = 1); the
  // cube keeps its shape by symmetry, so dE/da = 3 kv a^2 (a^3 - 1) + 12 kappa a + 12 Lambda = 0.
  Params p = with_line_tension(0.5);
  p.kv = 10;
  p.kappa_s = 0.2;
  relaxed_cube(p, 0.5);
}

// The mechanics hands its last forward pass to the tissue's geometry cache when that pass is at
// the end state (Mechanics::advance): the cache then holds faces and cells equal bit for bit to
// compute_geometry's, without a pass of its own. When the last pass was elsewhere (euler's error
// sample, at the half step, is the call's last evaluation) nothing is adopted and the cache
// computes its own.
TEST(Mechanics, GeometryCacheAdoptsTheEndStatesForwardPass) {
  const unsigned fc = kFaceGeometry | kCellGeometry;
  auto expect_equal_to_a_pass = [&](Tissue& t, const std::string& what) {
    Geometry ref;
    compute_geometry(t.topo, t.X, ref);
    const Geometry& g = t.geometry(fc);
    EXPECT_TRUE((g.face_centre.array() == ref.face_centre.array()).all()) << what;
    EXPECT_TRUE((g.face_vector.array() == ref.face_vector.array()).all()) << what;
    EXPECT_TRUE((g.face_area.array() == ref.face_area.array()).all()) << what;
    EXPECT_TRUE((g.face_volume.array() == ref.face_volume.array()).all()) << what;
    EXPECT_TRUE((g.cell_volume.array() == ref.cell_volume.array()).all()) << what;
    EXPECT_TRUE((g.cell_area.array() == ref.cell_area.array()).all()) << what;
  };
  for (const std::string integrator : {"euler", "rk"}) {
    Tissue t = perturbed_block(3, 3, 2, 0.05, 17);
    random_veq(t, 4);
    Params p;
    p.dt = 0.01;
    p.integrator = integrator;
    p.error_every = 0;
    Mechanics m(p);
    m.advance(t, 0.03);
    EXPECT_EQ(t.geometry_cache.adopted(), 1) << integrator;
    EXPECT_TRUE(t.geometry_cache.current(t.topo, t.topology_version, t.X, fc)) << integrator;
    EXPECT_FALSE(t.geometry_cache.current(t.topo, t.topology_version, t.X)) << integrator;  // no centroids
    const long passes = t.geometry_cache.passes();
    expect_equal_to_a_pass(t, integrator);
    EXPECT_EQ(t.geometry_cache.passes(), passes) << integrator;  // served from the adopted geometry
  }
  {
    // The hand-over exchanges arrays (GeometryCache::adopt_by_swap): the mechanics' own scratch
    // is then the cache's old arrays, stale and, after a division, of the old sizes. Calls after
    // calls, a division between them, on one and two threads: each call's cache is a pass's
    // geometry, and the centroids (not handed over) are computed at the right sizes.
    for (const int threads : {1, 2}) {
      Tissue t = perturbed_block(3, 3, 2, 0.05, 17);
      random_veq(t, 4);
      Params p;
      p.dt = 0.01;
      p.error_every = 0;
      p.threads = threads;
      Mechanics m(p);
      topo::DivisionParams dp;
      for (int call = 0; call < 4; ++call) {
        if (call == 2) {
          topo::OpStats s;
          ASSERT_TRUE(topo::divide_cell(t, 4, 0.0, dp, s));
          m.topology_changed(t);
        }
        m.advance(t, 0.02);
        const std::string what = "threads " + std::to_string(threads) + ", call " + std::to_string(call);
        EXPECT_EQ(t.geometry_cache.adopted(), call + 1) << what;
        const long passes = t.geometry_cache.passes();
        expect_equal_to_a_pass(t, what);
        EXPECT_EQ(t.geometry_cache.passes(), passes) << what;
      }
      Geometry ref;
      compute_geometry(t.topo, t.X, ref);
      const Geometry& all = t.geometry(kAllGeometry);
      ASSERT_EQ(all.cell_centroid.cols(), t.num_cells());
      EXPECT_TRUE((all.cell_centroid.array() == ref.cell_centroid.array()).all()) << "threads " << threads;
    }
  }
  Tissue t = perturbed_block(3, 3, 2, 0.05, 17);
  random_veq(t, 4);
  Params p;
  p.dt = 0.01;
  p.error_every = 1;  // every step's last evaluation is the error sample's, at X0 + h/2 V
  Mechanics m(p);
  m.advance(t, 0.01);
  EXPECT_EQ(t.geometry_cache.adopted(), 0);
  EXPECT_FALSE(t.geometry_cache.current(t.topo, t.topology_version, t.X, fc));
  expect_equal_to_a_pass(t, "after an error sample");
}
