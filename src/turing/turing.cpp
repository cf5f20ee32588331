#include "src/turing/turing.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_map>

#include "src/random/random.h"
#include "src/turing/core.h"

namespace tv::chem {

using detail::num;
using detail::require;

const param::Table<Params>& param_table() {
  using namespace param;
  // mean_<species>: bound to init_mean[species] (absent = the law's steady state)
  auto mean = [](const char* key, const char* species, const char* doc) {
    Key<Params> k{key, Value::Real, at_least(0), "N/L^3", doc, {}, {}, nullptr, nullptr, nullptr};
    const std::string s = species;
    k.get = [s](const Params& p) {
      auto it = p.init_mean.find(s);
      return it == p.init_mean.end() ? std::string() : shortest(it->second);
    };
    k.set = [s](Params& p, const Value& v) {
      p.init_mean[s] = v.kind == Value::Integer ? double(v.integer) : v.real;
    };
    k.problem = [s](const Params&) { return std::string(); };  // validate() checks every init_mean entry
    return k;
  };
  static const Table<Params> t = {
      text<Params>("model", &Params::model, "reaction law"),
      real<Params>("chi", &Params::chi, positive(), "1", "spatial characteristic chi = mu_A/mu_I [T]"),
      real<Params>("gamma", &Params::gamma, positive(), "1/T", "reaction rate gamma [T]"),
      real<Params>("phi", &Params::phi, positive(), "L", "inhibitor transport / gamma [T]"),
      real<Params>("rho_u", &Params::rho_u, positive(), "N/L^3", "reference concentration [P]"),
      real<Params>("dt", &Params::dt, positive(), "T", "chemistry step dt_m [T]"),
      choice<Params>("dt_units", &Params::dt_unit, "dt in model time, or in units of 1/gamma"),
      choice<Params>(
          "integrator", &Params::integrator,
          "chemistry integrator: euler (the paper), imex, imex2, split, ros2 (adaptive, for gamma >= 100), "
          "ros3p, ros34pw2 (adaptive, order 3), rodas4 (adaptive, order 4)"),
      real<Params>("step_tolerance", &Params::step_tolerance, positive(), "1",
                   "ros2, ros3p, ros34pw2, rodas4: local error tolerance per step (dt is then the largest step)"),
      real<Params>("reaction_tolerance", &Params::reaction_tolerance, positive(), "1",
                   "split: local error tolerance of the reaction substeps"),
      real<Params>("linear_tolerance", &Params::linear_tolerance, between(0, 1e-2), "1",
                   "ros2, ros3p, ros34pw2, rodas4 (iterative): relative residual of each stage solve "
                   "(BiCGSTAB); 0: 0.1 step_tolerance within [1e-12, 1e-6]"),
      real<Params>("tolerance", &Params::tolerance, positive(), "1",
                   "relative residual of the iterative transport solve (CG: imex, imex2)"),
      choice<Params>(
          "linear_solver", &Params::linear_solver,
          "implicit transport solve: iterative (CG; ros2: BiCGSTAB) or direct (LDL^T; ros2: sparse LU); "
          "cg and cholesky are deprecated names of iterative and direct"),
      choice<Params>("geometry", &Params::geometry,
                     "cell volumes and face areas within a coupling interval: end (the interval's end, held "
                     "fixed) or linear (linear in time from its start to its end; ros3p, ros34pw2, rodas4)"),
      choice<Params>("init", &Params::init,
                     "initial concentrations (uniform on [0, 2 mean], or = mean, or a CSV)"),
      text<Params>("init_csv", &Params::init_csv, "per-cell CSV for init = csv"),
      mean("mean_A", "A", "initial mean activator concentration [P]"),
      mean("mean_I", "I", "initial mean inhibitor concentration [P]"),
      real<Params>(
          "guard_factor", &Params::guard_factor, at_least(1), "1",
          "guard: a concentration above guard_factor x max(steady state, initial maximum) stops the run"),
      real<Params>(
          "guard_collapse", &Params::guard_collapse, between(0, 0.999999), "1",
          "guard (gierer-meinhardt): max over cells of rho_A below guard_collapse x rho_u is a collapse "
          "onto (0, 0)"),
      real<Params>(
          "guard_step_change", &Params::guard_step_change, positive(), "1",
          "guard (euler, imex, imex2, split): |change of rho in one step| above this x (|rho| + scale) "
          "stops the run"),
      integer<Params>("error_every", &Params::error_every, between(0, 1e9), "1",
                      "fixed-step methods: step-doubling error sample every k-th step (0: off; summary.json "
                      "error_estimate)"),
  };
  return t;
}

void validate(const Params& p) {
  auto fin = [](double x) { return std::isfinite(x); };
  param::check(param_table(), p, "turing");
  if (p.linear_tolerance > 0 && p.linear_tolerance < 1e-14)
    throw InvalidInput(
        "turing.linear_tolerance must be 0 (the default: 0.1 step_tolerance within [1e-12, 1e-6]) or in "
        "[1e-14, 0.01] (got " +
        num(p.linear_tolerance) + ")");
  if (p.geometry == GeometryInTime::Linear &&
      !(p.integrator == Integrator::Ros3p || p.integrator == Integrator::Ros34pw2 || p.integrator == Integrator::Rodas4))
    throw InvalidInput("turing.geometry = \"linear\" needs turing.integrator = ros3p, ros34pw2 or rodas4 (their "
                       "non-autonomous terms); got \"" + p.integrator.name() + "\"");
  for (const auto& e : reaction_entries()) param::check(e.keys, p, "turing");
  for (const auto& [k, v] : p.mu) require(fin(v) && v >= 0, "mu." + k, ">= 0", v);
  if (p.init == InitKind::Csv && p.init_csv.empty())
    throw InvalidInput("turing.init = \"csv\" needs turing.init_csv (a per-cell concentration file)");
  const auto law = make_reaction(p);  // throws on an unknown model
  const auto names = law->species();
  if (names.empty())
    throw InvalidInput("turing.model \"" + p.model + "\" has no species (set turing.init_mean)");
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
  detail::FaceList fl;
  fl.build(c, g);
  Eigen::MatrixXd rho = m;
  for (int j = 0; j < c.num_cells; ++j) rho.col(j) /= g.cell_volume[j];
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(m.rows(), m.cols());
  detail::add_transport(fl, rho, mu, out);
  return out;
}

// The shared core and the integrator chosen from it (src/turing/core.h, integrators.cpp).
struct Turing::Impl : detail::Core {
  std::unique_ptr<detail::ChemIntegrator> integrator;
  // (Re)builds the strategies p names: the transport solver and the integrator, each only
  // when its choice changed (or is not made yet).
  void choose_strategies(bool solver_changed) {
    if (!transport || solver_changed)
      transport = detail::make_transport_solver(p.linear_solver, p, cg_iterations);
    if (!integrator || integrator->kind() != p.integrator)
      integrator = detail::make_integrator(p.integrator, *this);
  }
};

Turing::Turing(const Params& p) : impl_(std::make_unique<Impl>()) {
  validate(p);
  impl_->p = p;
  impl_->law = make_reaction(p);
  impl_->names = impl_->law->species();
  impl_->mu = impl_->law->transport();
  impl_->ns = static_cast<int>(impl_->names.size());
  impl_->choose_strategies(true);
}
Turing::~Turing() = default;
Turing::Turing(Turing&&) noexcept = default;
Turing& Turing::operator=(Turing&&) noexcept = default;

const Params& Turing::params() const { return impl_->p; }
void Turing::set_params(const Params& p) {
  validate(p);
  auto law = make_reaction(p);
  if (law->species() != impl_->names)
    throw InvalidInput("turing.model: a stage cannot change the species (\"" + impl_->p.model + "\" -> \"" +
                       p.model + "\")");
  const bool solver_changed = p.linear_solver != impl_->p.linear_solver;
  impl_->p = p;
  impl_->choose_strategies(solver_changed);
  impl_->law = std::move(law);
  impl_->mu = impl_->law->transport();
  impl_->range_ready = false;  // the plausible range follows the new parameters
  geometry_changed();
}
const ReactionLaw& Turing::law() const { return *impl_->law; }
const std::vector<std::string>& Turing::params_species() const { return impl_->names; }
int Turing::species_index(const std::string& name) const {
  auto it = std::find(impl_->names.begin(), impl_->names.end(), name);
  return it == impl_->names.end() ? -1 : static_cast<int>(it - impl_->names.begin());
}
double Turing::time() const { return impl_->time; }
void Turing::set_time(double t) { impl_->time = t; }
double Turing::adaptive_step() const { return impl_->ros_h; }
void Turing::set_adaptive_step(double h) { impl_->ros_h = h; }
void Turing::save_state(const Tissue&, StateMap& out) const {
  state::put(out, "turing.time", impl_->time);
  state::put(out, "turing.adaptive_step", impl_->ros_h);
}
void Turing::load_state(const Tissue&, const StateMap& in) {
  state::get(in, "turing.time", impl_->time);
  if (state::get(in, "turing.adaptive_step", impl_->ros_h) && !(impl_->ros_h >= 0))
    state::bad("turing.adaptive_step", "must be >= 0");
}
long Turing::total_steps() const { return impl_->total_steps; }
long Turing::rejected_steps() const { return impl_->ros_rejected; }
long Turing::factorizations() const { return impl_->ros_factorizations; }
long Turing::solver_iterations() const { return impl_->cg_iterations; }
void Turing::geometry_changed() {
  impl_->topo_version = std::numeric_limits<std::uint64_t>::max();
  impl_->transport->geometry_changed(true);
  impl_->transport_radius_cache = -1;
}
long Turing::linear_calls() const { return impl_->linear_calls; }
long Turing::end_calls() const { return impl_->end_calls; }

StartGeometry StartGeometry::of(const Tissue& t, const Geometry& g) {
  StartGeometry s;
  s.cell_volume = g.cell_volume;
  const std::vector<int>& inner = t.topo.interior_faces;
  s.face_a.resize(inner.size());
  s.face_b.resize(inner.size());
  s.face_s.resize(inner.size());
  for (std::size_t i = 0; i < inner.size(); ++i) {
    s.face_a[i] = t.topo.face_cell0[inner[i]];
    s.face_b[i] = t.topo.face_cell1[inner[i]];
    s.face_s[i] = g.face_area[inner[i]];
  }
  s.ids = t.state.id;
  s.topology_version = t.topology_version;
  return s;
}

StepLimit Turing::step_limit(const Tissue& t, const Geometry& g) const {
  impl_->sync_geometry(t, g);
  return impl_->limit_at(t.state.m, g.cell_volume, t.state.id, impl_->p.step());
}

ErrorEstimate Turing::error_estimate() const {
  const Impl& I = *impl_;
  ErrorEstimate e;
  const bool adaptive = I.err_steps > 0;
  if (adaptive && I.ros_samples > 0) {
    e.absolute = I.ros_sample_sum / static_cast<double>(I.ros_samples) * static_cast<double>(I.err_steps);
    e.samples = I.ros_samples;
    const bool two = I.p.integrator == Integrator::Ros2;
    e.method = I.p.integrator.name() + ": step doubling on every " + std::to_string(I.p.error_every) +
               "th accepted step (Richardson, order " + (two ? "2" : "3") +
               "), mean local error x accepted steps";
  } else if (adaptive) {  // no samples (error_every = 0): the embedded estimates, an upper bound
    e.absolute = I.err_accum;
    e.samples = I.err_steps;
    e.method = I.p.integrator == Integrator::Ros2
                   ? "ros2: sum over accepted steps of the embedded first-order estimate h/2 |k1 + k2| (an "
                     "upper bound)"
                   : I.p.integrator.name() +
                         ": sum over accepted steps of the embedded order-2 estimate (an "
                         "upper bound)";
  }
  if (I.err_samples > 0) {
    e.absolute +=
        I.err_local_sum / static_cast<double>(I.err_samples) * static_cast<double>(I.err_fixed_steps);
    e.samples += I.err_samples;
    const std::string m =
        I.p.integrator == Integrator::Imex2
            ? "imex2: difference to an IMEX Euler step on every " + std::to_string(I.p.error_every) +
                  "th step (a first-order bound), mean x steps"
            : I.p.integrator.name() + ": step doubling on every " + std::to_string(I.p.error_every) +
                  "th step (Richardson, order 1), mean local error x steps";
    e.method = adaptive ? e.method + "; " + m : m;
  }
  if (e.samples == 0) {
    e.method = I.total_steps == 0 ? "no steps" : "not estimated (turing.error_every = 0)";
    if (I.total_steps > 0) e.absolute = std::numeric_limits<double>::quiet_NaN();
  }
  e.relative = I.last_max_rho > 0 ? e.absolute / I.last_max_rho : e.absolute;
  return e;
}

void Turing::reset_error_estimate() {
  Impl& I = *impl_;
  I.err_local_sum = I.err_accum = 0;
  I.err_samples = I.err_steps = I.err_fixed_steps = I.ros_samples = 0;
  I.ros_sample_sum = 0;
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
  initialise(t, t.geometry(kFaceGeometry | kCellGeometry), seed);
}

void Turing::initialise(Tissue& t, const Geometry& g, std::uint64_t seed) {
  const Impl& I = *impl_;
  const int nc = t.num_cells();
  t.state.species = I.names;
  t.state.m.resize(I.ns, nc);
  if (I.p.init == InitKind::Csv) {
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
      if (col[s] < 0)
        throw ReadError(path + ":1: no column `" + I.names[s] + "` (or `conc_" + I.names[s] + "`)");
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
      // an id must be an integer before the cast (casting NaN or 1e300 to int64 is undefined)
      if (!(std::abs(idv) < 9.0e18) || std::trunc(idv) != idv)
        throw InvalidInput(where + ": id `" + f[id_col] + "` is not an integer cell id");
      const auto id = static_cast<std::int64_t>(idv);
      auto it = index.find(id);
      if (it == index.end()) throw InvalidInput(where + ": no cell with id " + f[id_col] + " in the tissue");
      if (seen[it->second]) throw InvalidInput(where + ": cell id " + f[id_col] + " appears twice");
      seen[it->second] = 1;
      for (int s = 0; s < I.ns; ++s) {
        double r = 0;
        parse(col[s], r);
        if (!std::isfinite(r) || r < 0)
          throw InvalidInput(where + ": concentration " + I.names[s] + " = " + f[col[s]] +
                             " must be finite and >= 0");
        t.state.m(s, it->second) = r * g.cell_volume[it->second];
        if (!std::isfinite(t.state.m(s, it->second)))  // found by the fuzzer: 1.8e308 x volume
          throw InvalidInput(where + ": concentration " + I.names[s] + " = " + f[col[s]] +
                             " overflows when multiplied by the cell volume");
      }
    }
    for (int j = 0; j < nc; ++j)
      if (!seen[j]) throw InvalidInput(path + ": no row for cell id " + std::to_string(t.state.id[j]));
    return;
  }
  if (I.p.init == InitKind::Constant) {
    const auto ss = I.law->uniform_steady_state();
    for (int s = 0; s < I.ns; ++s) {
      auto it = I.p.init_mean.find(I.names[s]);
      const double mean = it != I.p.init_mean.end() ? it->second : ss[s];
      for (int j = 0; j < nc; ++j) t.state.m(s, j) = mean * g.cell_volume[j];
    }
    return;
  }
  std::mt19937_64 rng = rnd::stream(seed, "turing.init");  // its own stream (geometry/random_stream.h)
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

Stats Turing::advance(Tissue& t, const Geometry& g, double duration, const StartGeometry* start) {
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
  I.linear = false;
  if (I.p.geometry == GeometryInTime::Linear && start && start->ids == t.state.id &&
      start->cell_volume.size() == nc && (start->cell_volume.array() > 0).all()) {
    const detail::FaceList& fl = I.faces;
    const std::size_t nf = fl.s.size();
    bool ok = true;
    for (std::size_t i = 0; i < nf && ok; ++i) ok = fl.s[i] > 0;  // the products' pattern is the end's
    I.s0.assign(nf, 0.0);
    if (ok && start->topology_version == t.topology_version && start->face_s.size() == nf) {
      I.s0 = start->face_s;  // the same faces in the same order
    } else if (ok) {  // matched through the cell pairs (in face order where a pair has several)
      std::map<std::pair<int, int>, std::vector<std::size_t>> at;
      for (std::size_t k = start->face_s.size(); k-- > 0;)
        at[std::minmax(start->face_a[k], start->face_b[k])].push_back(k);
      for (std::size_t i = 0; i < nf; ++i) {
        auto it = at.find(std::minmax(fl.a[i], fl.b[i]));
        if (it == at.end() || it->second.empty()) continue;  // new within the interval: from 0
        I.s0[i] = start->face_s[it->second.back()];
        it->second.pop_back();
      }
    }
    if (ok) {
      I.linear = true;
      I.span = duration;
      I.v0 = start->cell_volume;
      I.v1 = g.cell_volume;
      I.vdot = (I.v1 - I.v0) / duration;
      I.s1 = fl.s;
      I.sdot.resize(nf);
      for (std::size_t i = 0; i < nf; ++i) I.sdot[i] = (I.s1[i] - I.s0[i]) / duration;
    }
  }
  if (I.p.geometry == GeometryInTime::Linear) ++(I.linear ? I.linear_calls : I.end_calls);
  auto end_geometry = [&I] {  // the end geometry's areas, as sync_geometry left them, after or on a throw
    if (I.linear) {
      I.faces.s = I.s1;
      ++I.weights_version;
    }
    I.linear = false;
  };
  try {
    I.integrator->advance(t, g, duration, I.p.step(), st);
  } catch (...) {
    end_geometry();
    throw;
  }
  end_geometry();
  return st;
}

double Turing::explicit_stability_limit(const Tissue& t, const Geometry& g) const {
  return impl_->limit_at_state(t, g);
}

double Turing::explicit_stability_limit_at_steady_state(const Tissue& t, const Geometry& g) const {
  return impl_->limit_at_steady_state(t, g);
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
