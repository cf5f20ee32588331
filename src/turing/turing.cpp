#include "src/turing/turing.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_map>

#include "src/random/random.h"

namespace tv::chem {
namespace {

std::string num(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

void require(bool ok, const std::string& key, const std::string& what, double got) {
  if (!ok) throw InvalidInput("turing." + key + " must be " + what + " (got " + num(got) + ")");
}

// Interior faces as flat (cell a, cell b, area) triples: what every transport loop uses.
struct FaceList {
  std::vector<int> a, b;
  std::vector<double> s;
  void build(const Compiled& c, const Geometry& g) {
    const std::size_t n = c.interior_faces.size();
    a.resize(n);
    b.resize(n);
    s.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const int f = c.interior_faces[i];
      a[i] = c.face_cell0[f];
      b[i] = c.face_cell1[f];
      s[i] = g.face_area[f];
    }
  }
};

// out += -mu L (rho) for each species row (rho = concentrations, nS x nC).
void add_transport(const FaceList& fl, const Eigen::MatrixXd& rho, const std::vector<double>& mu,
                   Eigen::MatrixXd& out) {
  const int ns = static_cast<int>(rho.rows());
  for (std::size_t i = 0; i < fl.s.size(); ++i) {
    const int a = fl.a[i], b = fl.b[i];
    const double s = fl.s[i];
    for (int m = 0; m < ns; ++m) {
      const double flux = mu[m] * s * (rho(m, b) - rho(m, a));  // into a
      out(m, a) += flux;
      out(m, b) -= flux;
    }
  }
}

}  // namespace

void validate(const Params& p) {
  auto fin = [](double x) { return std::isfinite(x); };
  require(fin(p.chi) && p.chi > 0, "chi", "> 0", p.chi);
  require(fin(p.gamma) && p.gamma > 0, "gamma", "> 0", p.gamma);
  require(fin(p.phi) && p.phi > 0, "phi", "> 0", p.phi);
  require(fin(p.rho_u) && p.rho_u > 0, "rho_u", "> 0", p.rho_u);
  require(fin(p.dt) && p.dt > 0, "dt", "> 0", p.dt);
  require(fin(p.tolerance) && p.tolerance > 0, "tolerance", "> 0", p.tolerance);
  require(fin(p.schnakenberg_a) && p.schnakenberg_a > 0, "schnakenberg_a", "> 0", p.schnakenberg_a);
  require(fin(p.schnakenberg_b) && p.schnakenberg_b > 0, "schnakenberg_b", "> 0", p.schnakenberg_b);
  for (const auto& [k, v] : p.mu) require(fin(v) && v >= 0, "mu." + k, ">= 0", v);
  if (p.integrator != "euler" && p.integrator != "imex" && p.integrator != "imex2")
    throw InvalidInput("turing.integrator must be \"euler\", \"imex\" or \"imex2\" (got \"" + p.integrator + "\")");
  if (p.dt_unit != "time" && p.dt_unit != "1/gamma")
    throw InvalidInput("turing.dt_unit must be \"time\" or \"1/gamma\" (got \"" + p.dt_unit + "\")");
  if (p.init != "uniform" && p.init != "constant" && p.init != "csv")
    throw InvalidInput("turing.init must be \"uniform\", \"constant\" or \"csv\" (got \"" + p.init + "\")");
  if (p.init == "csv" && p.init_csv.empty())
    throw InvalidInput("turing.init = \"csv\" needs turing.init_csv (a per-cell concentration file)");
  const auto law = make_reaction(p);  // throws on an unknown model
  const auto names = law->species();
  if (names.empty()) throw InvalidInput("turing.model \"" + p.model + "\" has no species (set turing.init_mean)");
  for (const auto& [k, v] : p.init_mean) {
    if (std::find(names.begin(), names.end(), k) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw InvalidInput("turing.init_mean." + k + ": model \"" + p.model + "\" has no species " + k +
                         " (its species: " + list + ")");
    }
    require(fin(v) && v >= 0, "init_mean." + k, ">= 0", v);
  }
  for (const auto& n : names)
    if (!p.init_mean.count(n) && law->uniform_steady_state().empty())
      throw InvalidInput("turing.init_mean." + n + " is missing (model \"" + p.model + "\" has no default)");
}

Eigen::MatrixXd transport_rate(const Compiled& c, const Geometry& g, const Eigen::MatrixXd& m,
                               const std::vector<double>& mu) {
  FaceList fl;
  fl.build(c, g);
  Eigen::MatrixXd rho = m;
  for (int j = 0; j < c.num_cells; ++j) rho.col(j) /= g.cell_volume[j];
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(m.rows(), m.cols());
  add_transport(fl, rho, mu, out);
  return out;
}

struct Turing::Impl {
  Params p;
  std::unique_ptr<ReactionLaw> law;
  std::vector<std::string> names;
  std::vector<double> mu;
  int ns = 0;
  double time = 0;
  long total_steps = 0;

  // Geometry the caches belong to.
  std::uint64_t topo_version = std::numeric_limits<std::uint64_t>::max();
  int cached_cells = -1;
  Eigen::VectorXd cached_volume, cached_area;
  FaceList faces;
  Eigen::SparseMatrix<double> lap;  // area-weighted Laplacian with explicit diagonal
  using Solver = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>;
  struct Factor {
    std::unique_ptr<Solver> solver;
    bool fresh = false;  // factored for the current geometry
  };
  // Keyed by c in (V + c L). The symbolic analysis (ordering) lives while the topology does;
  // a geometry change only re-runs the numeric factorisation.
  std::map<double, Factor> solvers;

  // Work arrays.
  Eigen::MatrixXd rho, rate, prev_m, prev_f;

  void sync_geometry(const Tissue& t, const Geometry& g) {
    const Compiled& c = t.topo;
    bool same = t.topology_version == topo_version && c.num_cells == cached_cells &&
                cached_volume.size() == g.cell_volume.size() && cached_volume == g.cell_volume;
    if (same) {
      for (std::size_t i = 0; i < c.interior_faces.size() && same; ++i)
        same = cached_area[static_cast<Eigen::Index>(i)] == g.face_area[c.interior_faces[i]];
    }
    if (same) return;
    if (t.topology_version != topo_version || c.num_cells != cached_cells) solvers.clear();
    for (auto& [coeff, f] : solvers) f.fresh = false;
    topo_version = t.topology_version;
    cached_cells = c.num_cells;
    cached_volume = g.cell_volume;
    faces.build(c, g);
    cached_area = Eigen::Map<const Eigen::VectorXd>(faces.s.data(), static_cast<Eigen::Index>(faces.s.size()));
    if (p.integrator != "euler") {
      std::vector<Eigen::Triplet<double>> trip;
      trip.reserve(4 * faces.s.size() + c.num_cells);
      for (int j = 0; j < c.num_cells; ++j) trip.emplace_back(j, j, 0.0);
      for (std::size_t i = 0; i < faces.s.size(); ++i) {
        const int a = faces.a[i], b = faces.b[i];
        const double s = faces.s[i];
        trip.emplace_back(a, a, s);
        trip.emplace_back(b, b, s);
        trip.emplace_back(a, b, -s);
        trip.emplace_back(b, a, -s);
      }
      lap.resize(c.num_cells, c.num_cells);
      lap.setFromTriplets(trip.begin(), trip.end());
      lap.makeCompressed();
    }
  }

  Solver& solver(double coeff) {
    Factor& f = solvers[coeff];
    if (f.solver && f.fresh) return *f.solver;
    Eigen::SparseMatrix<double> A = coeff * lap;
    A.diagonal() += cached_volume;
    if (!f.solver) {
      f.solver = std::make_unique<Solver>();
      f.solver->analyzePattern(A);
    }
    f.solver->factorize(A);
    if (f.solver->info() != Eigen::Success)
      throw SimulationError("chemistry: the implicit transport matrix could not be factored (a cell volume <= 0?)");
    f.fresh = true;
    return *f.solver;
  }

  // rho = m / v
  void concentrations(const Eigen::MatrixXd& m, const Eigen::VectorXd& v) {
    rho.resize(m.rows(), m.cols());
    for (Eigen::Index j = 0; j < m.cols(); ++j) rho.col(j) = m.col(j) / v[j];
  }
  // out = V R(rho)
  void reactions(const Eigen::VectorXd& v, Eigen::MatrixXd& out) {
    out.resize(rho.rows(), rho.cols());
    for (Eigen::Index j = 0; j < rho.cols(); ++j) {
      law->rates(rho.col(j).data(), out.col(j).data());
      out.col(j) *= v[j];
    }
  }

  void implicit_transport(Eigen::MatrixXd& rhs_m, double c_dt, const Eigen::VectorXd& v) {
    // rhs_m holds the right-hand side in molecule numbers; on return it holds m^{n+1}.
    for (int s = 0; s < ns; ++s) {
      Eigen::VectorXd rhs = rhs_m.row(s).transpose();
      if (mu[s] == 0) continue;  // (V) rho = rhs: m unchanged
      Eigen::VectorXd r = solver(c_dt * mu[s]).solve(rhs);
      rhs_m.row(s) = (r.array() * v.array()).matrix().transpose();
    }
  }

  // Linearised operator y = J x in concentration variables: J = -mu V^-1 L + J_R(rho_ref).
  void apply_jacobian(const Eigen::MatrixXd& jr, const Eigen::VectorXd& v, const Eigen::MatrixXd& x,
                      Eigen::MatrixXd& y) const {
    y = Eigen::MatrixXd::Zero(x.rows(), x.cols());
    add_transport(faces, x, mu, y);
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      y.col(j) /= v[j];
      const double* J = jr.col(j).data();
      for (int a = 0; a < ns; ++a)
        for (int b = 0; b < ns; ++b) y(a, j) += J[a * ns + b] * x(b, j);
    }
  }

  Eigen::MatrixXd reaction_jacobians(const Eigen::MatrixXd& rho_ref) const {
    Eigen::MatrixXd jr(ns * ns, rho_ref.cols());
    for (Eigen::Index j = 0; j < rho_ref.cols(); ++j) law->jacobian(rho_ref.col(j).data(), jr.col(j).data());
    return jr;
  }

  double power_limit(const Eigen::MatrixXd& rho_ref, const Eigen::VectorXd& v) const {
    const Eigen::MatrixXd jr = reaction_jacobians(rho_ref);
    std::mt19937_64 rng(12345);
    Eigen::MatrixXd x(ns, rho_ref.cols()), y;
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rnd::uniform(rng, -1, 1);
    double lambda = 0;
    for (int it = 0; it < 300; ++it) {
      x /= x.norm();
      apply_jacobian(jr, v, x, y);
      lambda = y.norm();
      if (!(lambda > 0)) return std::numeric_limits<double>::infinity();
      x = y;
    }
    return 2.0 / lambda;
  }
};

Turing::Turing(const Params& p) : impl_(std::make_unique<Impl>()) {
  validate(p);
  impl_->p = p;
  impl_->law = make_reaction(p);
  impl_->names = impl_->law->species();
  impl_->mu = impl_->law->transport();
  impl_->ns = static_cast<int>(impl_->names.size());
}
Turing::~Turing() = default;
Turing::Turing(Turing&&) noexcept = default;
Turing& Turing::operator=(Turing&&) noexcept = default;

const Params& Turing::params() const { return impl_->p; }
void Turing::set_params(const Params& p) {
  validate(p);
  auto law = make_reaction(p);
  if (law->species() != impl_->names)
    throw InvalidInput("turing.model: a stage cannot change the species (\"" + impl_->p.model + "\" -> \"" + p.model + "\")");
  impl_->p = p;
  impl_->law = std::move(law);
  impl_->mu = impl_->law->transport();
  geometry_changed();
}
const ReactionLaw& Turing::law() const { return *impl_->law; }
int Turing::species_index(const std::string& name) const {
  auto it = std::find(impl_->names.begin(), impl_->names.end(), name);
  return it == impl_->names.end() ? -1 : static_cast<int>(it - impl_->names.begin());
}
double Turing::time() const { return impl_->time; }
void Turing::set_time(double t) { impl_->time = t; }
long Turing::total_steps() const { return impl_->total_steps; }
void Turing::geometry_changed() {
  impl_->topo_version = std::numeric_limits<std::uint64_t>::max();
  impl_->solvers.clear();
}

namespace {
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream s(line);
  while (std::getline(s, cur, ',')) {
    const auto b = cur.find_first_not_of(" \t\r");
    const auto e = cur.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : cur.substr(b, e - b + 1));
  }
  return out;
}
}  // namespace

void Turing::initialise(Tissue& t, std::uint64_t seed) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  initialise(t, g, seed);
}

void Turing::initialise(Tissue& t, const Geometry& g, std::uint64_t seed) {
  const Impl& I = *impl_;
  const int nc = t.num_cells();
  t.state.species = I.names;
  t.state.m.resize(I.ns, nc);
  if (I.p.init == "csv") {
    const std::string& path = I.p.init_csv;
    std::ifstream in(path);
    if (!in) throw ReadError(path + ": cannot open the initial concentration file (turing.init_csv)");
    std::string line;
    if (!std::getline(in, line)) throw ReadError(path + ": empty file (expected a header `id,A,I`)");
    const auto header = split_csv(line);
    int id_col = -1;
    std::vector<int> col(I.ns, -1);
    for (int c = 0; c < static_cast<int>(header.size()); ++c) {
      if (header[c] == "id") id_col = c;
      for (int s = 0; s < I.ns; ++s)
        if (header[c] == I.names[s] || header[c] == "conc_" + I.names[s]) col[s] = c;
    }
    if (id_col < 0) throw ReadError(path + ":1: no `id` column in the header");
    for (int s = 0; s < I.ns; ++s)
      if (col[s] < 0) throw ReadError(path + ":1: no column `" + I.names[s] + "` (or `conc_" + I.names[s] + "`)");
    std::unordered_map<std::int64_t, int> index;
    for (int j = 0; j < nc; ++j) index[t.state.id[j]] = j;
    std::vector<char> seen(nc, 0);
    int lineno = 1;
    while (std::getline(in, line)) {
      ++lineno;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const auto f = split_csv(line);
      const std::string where = path + ":" + std::to_string(lineno);
      auto parse = [&](int c, double& out) {
        if (c >= static_cast<int>(f.size())) throw ReadError(where + ": too few columns");
        char* end = nullptr;
        out = std::strtod(f[c].c_str(), &end);
        if (f[c].empty() || *end != '\0') throw ReadError(where + ": `" + f[c] + "` is not a number");
      };
      double idv = 0;
      parse(id_col, idv);
      const auto id = static_cast<std::int64_t>(idv);
      auto it = index.find(id);
      if (it == index.end() || static_cast<double>(id) != idv)
        throw InvalidInput(where + ": no cell with id " + f[id_col] + " in the tissue");
      if (seen[it->second]) throw InvalidInput(where + ": cell id " + f[id_col] + " appears twice");
      seen[it->second] = 1;
      for (int s = 0; s < I.ns; ++s) {
        double r = 0;
        parse(col[s], r);
        if (!std::isfinite(r) || r < 0)
          throw InvalidInput(where + ": concentration " + I.names[s] + " = " + f[col[s]] + " must be >= 0");
        t.state.m(s, it->second) = r * g.cell_volume[it->second];
      }
    }
    for (int j = 0; j < nc; ++j)
      if (!seen[j]) throw InvalidInput(path + ": no row for cell id " + std::to_string(t.state.id[j]));
    return;
  }
  std::mt19937_64 rng(seed);
  if (I.p.init == "constant") {
    const auto ss = I.law->uniform_steady_state();
    for (int s = 0; s < I.ns; ++s) {
      auto it = I.p.init_mean.find(I.names[s]);
      const double mean = it != I.p.init_mean.end() ? it->second : ss[s];
      for (int j = 0; j < nc; ++j) t.state.m(s, j) = mean * g.cell_volume[j];
    }
    return;
  }
  randomise(t, g, rng);
}

void Turing::randomise(Tissue& t, const Geometry& g, std::mt19937_64& rng) {
  const Impl& I = *impl_;
  const int nc = t.num_cells();
  t.state.species = I.names;
  t.state.m.resize(I.ns, nc);
  const auto ss = I.law->uniform_steady_state();
  std::vector<double> mean(I.ns);
  for (int s = 0; s < I.ns; ++s) {
    auto it = I.p.init_mean.find(I.names[s]);
    mean[s] = it != I.p.init_mean.end() ? it->second : ss[s];
  }
  for (int j = 0; j < nc; ++j)
    for (int s = 0; s < I.ns; ++s) t.state.m(s, j) = rnd::uniform(rng, 0, 2 * mean[s]) * g.cell_volume[j];
}

Stats Turing::advance(Tissue& t, const Geometry& g, double duration) {
  Impl& I = *impl_;
  const int nc = t.num_cells();
  if (t.state.m.rows() != I.ns || t.state.m.cols() != nc)
    throw SimulationError("chemistry: the state has " + std::to_string(t.state.m.rows()) + " x " +
                          std::to_string(t.state.m.cols()) + " molecule numbers, expected " +
                          std::to_string(I.ns) + " x " + std::to_string(nc) + " (call initialise first)");
  Stats st;
  st.t = I.time;
  if (!(duration > 0)) {
    st.min_m = nc ? t.state.m.minCoeff() : 0;
    return st;
  }
  for (int j = 0; j < nc; ++j)
    if (!(g.cell_volume[j] > 0))
      throw SimulationError("chemistry at t = " + num(I.time) + ": cell id " + std::to_string(t.state.id[j]) +
                           " has volume " + num(g.cell_volume[j]) + " <= 0 (inverted cell)");
  I.sync_geometry(t, g);
  const double h = I.p.step();
  const long n = std::max<long>(1, static_cast<long>(std::ceil(duration / h * (1 - 1e-12))));
  const double dt = duration / static_cast<double>(n);
  st.dt = dt;
  const Eigen::VectorXd& v = g.cell_volume;
  Eigen::MatrixXd& m = t.state.m;

  const double t0 = I.time;
  for (long k = 0; k < n; ++k) {
    I.concentrations(m, v);
    if (I.p.integrator == "euler") {
      I.reactions(v, I.rate);
      add_transport(I.faces, I.rho, I.mu, I.rate);
      m += dt * I.rate;
    } else if (I.p.integrator == "imex" || k == 0) {
      I.reactions(v, I.rate);
      if (I.p.integrator == "imex2") {
        I.prev_m = m;
        I.prev_f = I.rate;
      }
      m += dt * I.rate;
      I.implicit_transport(m, dt, v);
    } else {  // imex2, k >= 1
      I.reactions(v, I.rate);
      Eigen::MatrixXd rhs = (4.0 * m - I.prev_m + 2 * dt * (2 * I.rate - I.prev_f)) / 3.0;
      I.prev_m = m;
      I.prev_f = I.rate;
      I.implicit_transport(rhs, 2.0 * dt / 3.0, v);
      m = std::move(rhs);
    }
    ++I.total_steps;
    I.time = t0 + dt * static_cast<double>(k + 1);

    // Blow-up detection: non-finite or negative beyond round-off, or outside the law's domain.
    for (int j = 0; j < nc; ++j) {
      const double tol = 1e-12 * v[j] * (1 + m.col(j).cwiseAbs().maxCoeff() / v[j]);
      std::string problem;
      int bad = -1;
      for (int s = 0; s < I.ns && bad < 0; ++s) {
        const double x = m(s, j);
        if (!std::isfinite(x)) {
          bad = s;
          problem = "m_" + I.names[s] + " is " + num(x);
        } else if (x < -tol) {
          bad = s;
          problem = "m_" + I.names[s] + " = " + num(x) + " is negative beyond round-off";
        }
      }
      if (bad < 0) {
        Eigen::VectorXd r = m.col(j) / v[j];
        problem = I.law->domain_problem(r.data());
        if (problem.empty()) continue;
      }
      std::ostringstream msg;
      msg << "chemistry blew up at t = " << num(I.time) << " (step " << I.total_steps << ", " << (k + 1)
          << " of this call): cell id " << t.state.id[j] << ": " << problem << ". ";
      const double limit = explicit_stability_limit_at_steady_state(t, g);
      const double mu_max = *std::max_element(I.mu.begin(), I.mu.end());
      if (I.p.integrator == "euler" && dt > limit) {
        msg << "Likely cause: Δt_m = " << num(dt) << " exceeds the explicit stability limit ≈ " << num(limit)
            << " for γφ = " << num(mu_max) << " (use integrator = \"imex\", or dt < " << num(limit) << ")";
      } else if (I.p.integrator == "euler") {
        msg << "Likely cause: the reactions themselves diverge (Δt_m = " << num(dt)
            << " is below the transport stability limit ≈ " << num(limit)
            << "); initial inhibitor near 0 makes m_A^2/m_I explode: use a smaller dt or raise init_mean.I";
      } else {
        msg << "Likely cause: the explicit reaction step is too large for γ = " << num(I.p.gamma)
            << " (γ Δt_m = " << num(I.p.gamma * dt) << "); use a smaller dt";
      }
      throw SimulationError(msg.str());
    }
  }
  st.steps = n;
  st.t = I.time;
  st.min_m = nc ? m.minCoeff() : 0;
  return st;
}

double Turing::explicit_stability_limit(const Tissue& t, const Geometry& g) const {
  impl_->sync_geometry(t, g);
  Eigen::MatrixXd rho = t.state.m;
  for (int j = 0; j < t.num_cells(); ++j) rho.col(j) /= g.cell_volume[j];
  return impl_->power_limit(rho, g.cell_volume);
}

double Turing::explicit_stability_limit_at_steady_state(const Tissue& t, const Geometry& g) const {
  const auto ss = impl_->law->uniform_steady_state();
  if (ss.empty()) return explicit_stability_limit(t, g);
  impl_->sync_geometry(t, g);
  Eigen::MatrixXd rho(impl_->ns, t.num_cells());
  for (int s = 0; s < impl_->ns; ++s) rho.row(s).setConstant(ss[s]);
  return impl_->power_limit(rho, g.cell_volume);
}

double Turing::explicit_stability_bound(const Tissue& t, const Geometry& g) const {
  // Gershgorin on J = -mu V^-1 L + J_R: row (M, j) has |diag| + off-diagonal sum
  //   mu_M (2 sum_k s_jk) / v_j  +  sum_N |J_R,MN|.
  const Impl& I = *impl_;
  impl_->sync_geometry(t, g);
  const int nc = t.num_cells();
  Eigen::VectorXd ssum = Eigen::VectorXd::Zero(nc);
  for (std::size_t i = 0; i < I.faces.s.size(); ++i) {
    ssum[I.faces.a[i]] += I.faces.s[i];
    ssum[I.faces.b[i]] += I.faces.s[i];
  }
  std::vector<double> J(I.ns * I.ns);
  double radius = 0;
  for (int j = 0; j < nc; ++j) {
    Eigen::VectorXd r = t.state.m.col(j) / g.cell_volume[j];
    I.law->jacobian(r.data(), J.data());
    for (int a = 0; a < I.ns; ++a) {
      double row = I.mu[a] * 2 * ssum[j] / g.cell_volume[j];
      for (int b = 0; b < I.ns; ++b) row += std::abs(J[a * I.ns + b]);
      radius = std::max(radius, row);
    }
  }
  return radius > 0 ? 2.0 / radius : std::numeric_limits<double>::infinity();
}

}  // namespace tv::chem
