// The fuzzing harness shared by the mutation driver (tests/test_fuzz.cpp) and the regression
// tests: one entry point per reader, a deterministic mutator, and the seed inputs (written by
// the project itself). Each entry point feeds one input to a reader and returns
//   Loaded   the reader accepted it and the result passed every invariant check, or
//   Refused  the reader threw the project's ReadError / InvalidInput;
// anything else (another exception, a violated invariant: Violation) is a finding. A crash, a
// sanitizer report or a hang is a finding too, and leaves the input in the work file.
#pragma once
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/validity.h"
#include "src/checkpoint.h"
#include "src/random/state_text.h"
#include "src/scene/scene.h"
#include "src/turing/turing.h"
#include "src/vtu_read.h"

namespace tv::fuzz {

enum class Outcome { Loaded, Refused };

// A reader returned data that breaks an invariant (invalid data let through).
struct Violation : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline void need(bool ok, const std::string& what) {
  if (!ok) throw Violation(what);
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
}
inline std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Invariants of every tissue a reader hands out; then the geometry and the exact validity
// checks run on it (they must not crash on anything a reader accepts).
inline void check_tissue_invariants(const Tissue& t) {
  need(t.num_cells() > 0, "a loaded tissue has no cells");
  need(t.X.allFinite(), "a loaded tissue has a non-finite vertex position");
  need(t.state.size() == t.num_cells(), "cell state size differs from the cell count");
  const Compiled& c = t.topo;
  for (int v : c.face_vtx) need(v >= 0 && v < t.X.cols(), "a face refers to a vertex out of range");
  Geometry g;
  compute_geometry(c, t.X, g);
  (void)check_tissue(t);
}

inline void check_state_invariants(const CellState& s, int cells) {
  need(s.size() == cells, "state size differs from the cell count");
  need(s.m.cols() == cells || s.species.empty(), "amount matrix has the wrong number of columns");
  need(s.m.rows() == static_cast<Eigen::Index>(s.species.size()),
       "amount matrix rows differ from the species");
  for (Eigen::Index i = 0; i < s.m.size(); ++i)
    need(std::isfinite(s.m.data()[i]) && s.m.data()[i] >= 0, "an amount is negative or not finite");
  std::set<std::int64_t> ids;
  std::int64_t max_id = -1;
  for (int j = 0; j < cells; ++j) {
    need(ids.insert(s.id[j]).second, "two cells share an id");
    max_id = std::max(max_id, s.id[j]);
    need(std::isfinite(s.v_eq[j]) && s.v_eq[j] >= 0, "v_eq negative or not finite");
    need(std::isfinite(s.birth_t[j]) && std::isfinite(s.lambda_ref[j]),
         "birth time or lambda_ref not finite");
  }
  need(s.next_id > max_id, "next_id is not above every id (ids would be reused)");
}

// ---- one entry point per reader --------------------------------------------------------
template <class F>
Outcome guarded(F&& f) {
  try {
    f();
    return Outcome::Loaded;
  } catch (const ReadError&) {
    return Outcome::Refused;
  } catch (const InvalidInput&) {
    return Outcome::Refused;
  }
}

// A mesh file through the importer (assimp), then the network built from it.
inline Outcome load_obj(const std::string& path) {
  return guarded([&] {
    const PolyTissue p = import_tissue(path);
    check_tissue_invariants(Tissue::from_polys(p, path));
  });
}

inline Outcome load_vtu(const std::string& path) {
  return guarded([&] {
    const VtuTissue v = read_vtk_any(path);
    const Tissue t = Tissue::from_polys(v.polys, path);
    check_tissue_invariants(t);
    for (const auto& [name, vals] : v.fields) {
      need(static_cast<int>(vals.size()) == t.num_cells(), "cell field " + name + " has the wrong length");
      for (double x : vals) need(std::isfinite(x), "cell field " + name + " holds a non-finite value");
    }
  });
}

inline Outcome load_checkpoint(const std::string& path) {
  return guarded([&] {
    const Checkpoint cp = read_checkpoint(path);
    check_tissue_invariants(cp.tissue);
    check_state_invariants(cp.tissue.state, cp.tissue.num_cells());
    const RunClock& k = cp.clock;
    need(std::isfinite(k.t) && k.t >= 0, "clock time negative or not finite");
    need(k.step >= 0, "negative step count");
    need(k.next_output >= 0 && k.next_output <= 100000000, "next_output out of range");
    need(std::isfinite(k.next_output_t) && k.next_output_t >= 0, "next_output time negative or not finite");
    need(k.rng_state.empty() || rnd::parse_mt19937_64(k.rng_state).has_value(),
         "rng state accepted but not parseable");
  });
}

// Scene text (TOML). A scene that loads must round-trip through its resolved text and keep
// the run loop's time limits (a step that advances the clock, a bounded number of outputs).
inline Outcome load_scene(const std::string& text) {
  return guarded([&] {
    const scene::Scene s = scene::Scene::parse(text, "fuzz.toml");
    const double t_end = s.real("run", "t_end"), dt = s.real("run", "dt"), every = s.real("output", "every");
    need(std::isfinite(t_end) && t_end >= 0, "run.t_end negative or not finite");
    need(std::isfinite(dt) && dt > 1e-12 * std::max(1.0, t_end), "run.dt cannot advance the clock");
    need(std::isfinite(every) && every > 0 && t_end / every <= 1e7, "output.every gives unbounded outputs");
    // the first line names the source; the rest must be the same after a second parse
    auto body = [](const std::string& r) { return r.substr(r.find('\n')); };
    const std::string resolved = s.resolved_toml();
    const scene::Scene again = scene::Scene::parse(resolved, "resolved.toml");
    need(body(again.resolved_toml()) == body(resolved), "the resolved scene does not round-trip");
  });
}

// A per-cell initial concentration CSV (turing.init = "csv") on `base`.
inline Outcome load_csv(const std::string& path, const Tissue& base) {
  return guarded([&] {
    chem::Params p;
    p.init = "csv";
    p.init_csv = path;
    chem::Turing turing(p);
    Tissue t = base;
    turing.initialise(t, 1);
    check_state_invariants(t.state, t.num_cells());
  });
}

// ---- seeds: inputs written by the project itself ---------------------------------------
struct Seeds {
  Tissue tissue;  // a small vesicle, concentrations set
  std::string obj, vtu, checkpoint, scene, csv;
  std::string vtu_binary;  // the same VTU, zlib-compressed appended (export_vtu's default)
  std::string vtk_legacy;  // ParaView 5.11's legacy binary .vtk of a 6-cell aggregate (tests/data/vtk)
};

inline Seeds make_seeds(const std::string& dir) {
  std::filesystem::create_directories(dir);
  Seeds s;
  s.tissue = Tissue::from_polys(build_vesicle(8, 3), "vesicle");
  Tissue& t = s.tissue;
  chem::Params p;
  chem::Turing turing(p);
  turing.initialise(t, 7);
  t.state.v_eq.assign(t.num_cells(), 1.0);
  export_obj(dir + "/seed.obj", t.topo, t.X, &t.state.id);
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  CellFields fields;
  fields.emplace_back("id", std::vector<double>(t.state.id.begin(), t.state.id.end()));
  fields.emplace_back("volume",
                      std::vector<double>(g.cell_volume.data(), g.cell_volume.data() + t.num_cells()));
  std::vector<double> a(t.num_cells());
  for (int j = 0; j < t.num_cells(); ++j) a[j] = t.state.m(0, j) / g.cell_volume[j];
  fields.emplace_back("conc_A", a);
  export_vtu(dir + "/seed.vtu", t.topo, t.X, fields, {true});
  export_vtu(dir + "/seed_binary.vtu", t.topo, t.X, fields);
  RunClock clk;
  clk.t = 2.5;
  clk.step = 500;
  clk.next_output = 3;
  clk.next_output_t = 3.0;
  std::mt19937_64 rng(11);
  rng.discard(5);
  std::ostringstream rs;
  rs << rng;
  clk.rng_state = rs.str();
  clk.extra["turing.adaptive_step"] = "0x1p-7";
  write_checkpoint(dir + "/seed.tvc", t, clk, scene::Scene::default_text());
  std::ostringstream csv;
  csv << "id,A,I\n";
  for (int j = 0; j < t.num_cells(); ++j)
    csv << t.state.id[j] << "," << 0.1 * (j + 1) << "," << 0.05 * (j + 2) << "\n";
  write_text(dir + "/seed.csv", csv.str());
  s.obj = read_text(dir + "/seed.obj");
  s.vtu = read_text(dir + "/seed.vtu");
  s.vtu_binary = read_text(dir + "/seed_binary.vtu");
  s.vtk_legacy = read_text(std::string(TV_SOURCE_DIR) + "/tests/data/vtk/paraview_legacy_binary.vtk");
  s.checkpoint = read_text(dir + "/seed.tvc");
  s.scene =
      scene::Scene::default_text() +
      "\n[mechanics]\ndt = 0.005\n[growth]\ntau_cycle = 50\n[division]\n[reconnection]\n\n[[stage]]\nt = 5\n"
      "actions = [\"randomise\"]\n[stage.set]\n\"turing.chi\" = 0.2\n";
  s.csv = csv.str();
  return s;
}

// ---- the mutator ------------------------------------------------------------------------
// Deterministic for a given generator state. Numbers (decimal, hexadecimal floats, integers)
// are found as tokens and replaced by edge values or shifted by one; lines are duplicated,
// deleted and swapped; bits are flipped; the input is truncated; tokens are swapped.
class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  std::string mutate(const std::string& in) {
    std::string s = in;
    const int rounds = 1 + static_cast<int>(pick(3));
    for (int r = 0; r < rounds && !s.empty(); ++r) s = once(s);
    return s;
  }

 private:
  std::mt19937_64 rng_;
  std::uint64_t pick(std::uint64_t n) { return n ? rng_() % n : 0; }

  static bool numchar(char c) {
    return std::isxdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+' || c == 'x' ||
           c == 'X' || c == 'p' || c == 'P';
  }
  // [begin, end) of the number tokens (a token starts with a digit, or a sign then a digit)
  std::vector<std::pair<std::size_t, std::size_t>> numbers(const std::string& s) const {
    std::vector<std::pair<std::size_t, std::size_t>> out;
    for (std::size_t i = 0; i < s.size();) {
      const bool starts = std::isdigit(static_cast<unsigned char>(s[i])) ||
                          ((s[i] == '-' || s[i] == '+') && i + 1 < s.size() &&
                           std::isdigit(static_cast<unsigned char>(s[i + 1])));
      const bool boundary = i == 0 || !std::isalnum(static_cast<unsigned char>(s[i - 1]));
      if (starts && boundary) {
        std::size_t e = i + 1;
        while (e < s.size() && numchar(s[e])) ++e;
        out.emplace_back(i, e);
        i = e;
      } else {
        ++i;
      }
    }
    return out;
  }
  std::vector<std::size_t> line_starts(const std::string& s) const {
    std::vector<std::size_t> out{0};
    for (std::size_t i = 0; i + 1 < s.size(); ++i)
      if (s[i] == '\n') out.push_back(i + 1);
    return out;
  }
  std::string edge_value() {
    static const char* v[] = {"nan",
                              "-nan",
                              "inf",
                              "-inf",
                              "NaN",
                              "-1",
                              "0",
                              "1",
                              "-0",
                              "1e308",
                              "-1e308",
                              "1e-320",
                              "2147483647",
                              "2147483648",
                              "-2147483649",
                              "4294967296",
                              "9223372036854775807",
                              "-9223372036854775808",
                              "18446744073709551616",
                              "99999999999999999999999",
                              "1000000000",
                              "0x1p+1023",
                              "0x1.fffffffffffffp+1023",
                              "1e400",
                              "3",
                              "4",
                              "100000",
                              "0.0",
                              "1e-300",
                              "+",
                              "-",
                              "."};
    return v[pick(sizeof v / sizeof v[0])];
  }
  std::string once(const std::string& s) {
    switch (pick(9)) {
      case 0: {  // flip one bit
        std::string o = s;
        o[pick(o.size())] ^= static_cast<char>(1u << pick(8));
        return o;
      }
      case 1:
      case 2: {  // replace a number by an edge value
        const auto nums = numbers(s);
        if (nums.empty()) return s;
        const auto [b, e] = nums[pick(nums.size())];
        return s.substr(0, b) + edge_value() + s.substr(e);
      }
      case 3: {  // shift an integer by +-1 (off-by-one indices and counts)
        const auto nums = numbers(s);
        if (nums.empty()) return s;
        const auto [b, e] = nums[pick(nums.size())];
        const std::string tok = s.substr(b, e - b);
        if (tok.find_first_not_of("-0123456789") != std::string::npos || tok.size() > 15) return s;
        const long long v = std::stoll(tok) + (pick(2) ? 1 : -1);
        return s.substr(0, b) + std::to_string(v) + s.substr(e);
      }
      case 4:  // truncate
        return s.substr(0, pick(s.size()));
      case 5: {  // duplicate a line
        const auto ls = line_starts(s);
        const std::size_t b = ls[pick(ls.size())];
        const std::size_t e =
            std::min(s.size(), s.find('\n', b) == std::string::npos ? s.size() : s.find('\n', b) + 1);
        return s.substr(0, e) + s.substr(b, e - b) + s.substr(e);
      }
      case 6: {  // delete a line
        const auto ls = line_starts(s);
        const std::size_t b = ls[pick(ls.size())];
        const std::size_t e = s.find('\n', b) == std::string::npos ? s.size() : s.find('\n', b) + 1;
        return s.substr(0, b) + s.substr(e);
      }
      case 7: {  // swap two lines
        const auto ls = line_starts(s);
        std::vector<std::string> lines;
        for (std::size_t i = 0; i < ls.size(); ++i)
          lines.push_back(s.substr(ls[i], (i + 1 < ls.size() ? ls[i + 1] : s.size()) - ls[i]));
        std::swap(lines[pick(lines.size())], lines[pick(lines.size())]);
        std::string o;
        for (const auto& l : lines) o += l;
        return o;
      }
      default: {  // copy one number over another (cross-references: counts, indices)
        const auto nums = numbers(s);
        if (nums.size() < 2) return s;
        const auto [b1, e1] = nums[pick(nums.size())];
        const auto [b2, e2] = nums[pick(nums.size())];
        return s.substr(0, b2) + s.substr(b1, e1 - b1) + s.substr(e2);
      }
    }
  }
};

}  // namespace tv::fuzz
