#include "src/checkpoint.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "geometry/io.h"
#include "src/random/state_text.h"

namespace tv {
namespace {
const char* kMagic = "turingvertex-checkpoint 2";
const char* kMagicV1 = "turingvertex-checkpoint 1";

constexpr long kMaxOutputs = 100000000;  // output index (int counter, %04d file names)
constexpr long kMaxSpecies = 64;         // rows of the amount matrix
constexpr long kMaxFacesPerCell = 100000;

std::string hex(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%a", v);
  return b;
}

// Reads whitespace-separated tokens, tracking the line for messages.
struct Reader {
  Reader(std::istream& i, std::string p) : in(i), path(std::move(p)) {}
  std::istream& in;
  std::string path;
  int line = 1;
  std::string cur;
  std::istringstream ls;
  bool next_line() {
    if (!std::getline(in, cur)) return false;
    ++line;
    ls.clear();
    ls.str(cur);
    return true;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw ReadError(path + ":" + std::to_string(line) + ": " + what);
  }
  std::string word() {
    std::string w;
    while (!(ls >> w)) {
      if (!next_line()) fail("unexpected end of file (truncated checkpoint?)");
    }
    return w;
  }
  void expect(const std::string& w) {
    const std::string got = word();
    if (got != w) fail("expected '" + w + "', found '" + got + "'");
  }
  double real() {
    const std::string w = word();
    char* end = nullptr;
    const double v = std::strtod(w.c_str(), &end);
    if (end == w.c_str() || *end) fail("not a number: '" + w + "'");
    return v;
  }
  // A number that must be finite (every stored double is); `what` names it in the message.
  double finite(const std::string& what) {
    const double v = real();
    if (!std::isfinite(v)) invalid(what + " is " + std::to_string(v) + " (must be finite)");
    return v;
  }
  long integer() {
    const std::string w = word();
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(w.c_str(), &end, 10);
    if (end == w.c_str() || *end) fail("not an integer: '" + w + "'");
    if (errno == ERANGE) fail("integer out of range: '" + w + "'");
    return v;
  }
  // An integer in [lo, hi]; `what` names it.
  long integer_in(long lo, long hi, const std::string& what) {
    const long v = integer();
    if (v < lo || v > hi)
      invalid(what + " = " + std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " +
              std::to_string(hi) + "]");
    return v;
  }
  // Understood but invalid (exit code 1), naming the line.
  [[noreturn]] void invalid(const std::string& what) const {
    throw InvalidInput(path + ":" + std::to_string(line) + ": " + what);
  }
  std::string rest_of_line() {
    std::string r;
    std::getline(ls, r);
    if (!r.empty() && r[0] == ' ') r.erase(0, 1);
    return r;
  }
};

// Module state stored as "extra KEY VALUE": one line of text; the keys this reader knows are
// checked for their meaning too.
void check_extra(const std::string& key, const std::string& value, const Reader& r) {
  if (value.empty()) r.invalid("extra " + key + " has no value");
  if (key == "turing.adaptive_step") {
    char* end = nullptr;
    const double h = std::strtod(value.c_str(), &end);
    if (end == value.c_str() || *end || !std::isfinite(h) || h < 0)  // 0: no adaptive step taken yet
      r.invalid("extra turing.adaptive_step = '" + value + "' is not a finite step >= 0");
  }
  // a random stream's state (docs/random.md): refused here already, not only when a run continues it
  if (key.rfind("rng.", 0) == 0) {
    if (std::string why; !rnd::parse_mt19937_64(value, &why))
      r.invalid("extra " + key + ": not a random-number generator state: " + why);
  }
}

}  // namespace

bool is_checkpoint(const std::string& path) {
  std::ifstream f(path);
  std::string first;
  return f && std::getline(f, first) && (first == kMagic || first == kMagicV1);
}

void write_checkpoint(const std::string& path, const Tissue& t, const RunClock& clock, const std::string& scene) {
  std::ostringstream s;
  s << kMagic << "\n";
  s << "time " << hex(clock.t) << "\nstep " << clock.step << "\nnext_output " << clock.next_output << " "
    << hex(clock.next_output_t) << "\n";
  for (const auto& [k, v] : clock.extra) s << "extra " << k << " " << v << "\n";
  s << "next_id " << t.state.next_id << "\n";
  s << "vertices " << t.X.cols() << "\n";
  for (int v = 0; v < t.X.cols(); ++v) s << hex(t.X(0, v)) << " " << hex(t.X(1, v)) << " " << hex(t.X(2, v)) << "\n";
  s << "species " << t.state.species.size();
  for (const auto& n : t.state.species) s << " " << n;
  s << "\ncells " << t.topo.num_cells << "\n";
  const Compiled& c = t.topo;
  for (int j = 0; j < c.num_cells; ++j) {
    const auto& st = t.state;
    s << "cell " << st.id[j] << " " << st.parent[j] << " " << hex(st.birth_t[j]) << " " << hex(st.v_eq[j]) << " "
      << hex(st.lambda_ref[j]);
    for (int k = 0; k < st.m.rows(); ++k) s << " " << hex(st.m(k, j));
    s << " " << c.cell_face_count(j) << "\n";
    for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
      const int f = c.cell_face[p];
      const int b = c.face_ptr[f], e = c.face_ptr[f + 1];
      s << " " << static_cast<int>(c.face_kind[f]) << " " << (e - b);
      if (c.cell_face_sign[p] > 0)
        for (int q = b; q < e; ++q) s << " " << c.face_vtx[q];
      else
        for (int q = e - 1; q >= b; --q) s << " " << c.face_vtx[q];
      s << "\n";
    }
  }
  s << "scene " << std::count(scene.begin(), scene.end(), '\n') + 1 << "\n" << scene << "\nend\n";
  // temporary file, fsync, rename, fsync of the folder (see checkpoint.h); a failure is a
  // WriteError (exit 3): the run stops with status "failed" naming the file
  write_file_atomic(path, s.str(), "the checkpoint");
}

namespace {

// The run clock: time, step, next output, (format 1) the one stream, the extra entries. Returns
// the word after the extras.
std::string read_clock(Reader& r, bool v2, RunClock& clock) {
  r.expect("time");
  clock.t = r.finite("time");
  if (clock.t < 0) r.invalid("time is negative");
  r.expect("step");
  clock.step = r.integer_in(0, std::numeric_limits<long>::max() / 2, "step");
  r.expect("next_output");
  // output numbers go into %04d file names and an int counter: keep far below INT_MAX
  clock.next_output = static_cast<int>(r.integer_in(0, kMaxOutputs, "next_output"));
  clock.next_output_t = r.finite("next_output time");
  if (clock.next_output_t < 0) r.invalid("next_output time is negative");
  clock.format = v2 ? 2 : 1;
  if (clock.format == 1) {
    r.expect("rng");
    clock.rng_state = r.rest_of_line();
    // empty: no stream saved (a library caller without one)
    if (std::string why; !clock.rng_state.empty() && !rnd::parse_mt19937_64(clock.rng_state, &why))
      r.invalid("rng: not a random-number generator state: " + why);
  }
  std::string w = r.word();
  while (w == "extra") {
    const std::string k = r.word();
    clock.extra[k] = r.rest_of_line();
    check_extra(k, clock.extra[k], r);
    w = r.word();
  }
  return w;
}

std::vector<std::string> read_species(Reader& r) {
  r.expect("species");
  const long ns = r.integer_in(0, kMaxSpecies, "species count");
  std::vector<std::string> species;
  for (long k = 0; k < ns; ++k) {
    species.push_back(r.word());
    for (long q = 0; q < k; ++q)
      if (species[q] == species.back()) r.invalid("species '" + species.back() + "' is listed twice");
  }
  return species;
}

// Cell j: its state (id, parent, birth time, v_eq, lambda_ref, amounts) and its faces into p.
void read_cell(Reader& r, long j, long nv, std::set<std::int64_t>& ids, CellState& st, PolyTissue& p) {
  const auto ns = static_cast<long>(st.species.size());
  r.expect("cell");
  const std::string cj = "cell " + std::to_string(j);
  st.id[j] = r.integer_in(0, std::numeric_limits<long>::max() / 2, cj + " id");
  if (!ids.insert(st.id[j]).second)
    r.invalid(cj + " has id " + std::to_string(st.id[j]) + ", used by an earlier cell");
  st.parent[j] = r.integer_in(-1, std::numeric_limits<long>::max() / 2, cj + " parent");
  st.birth_t[j] = r.finite(cj + " birth time");
  st.v_eq[j] = r.finite(cj + " v_eq");
  if (st.v_eq[j] < 0) r.invalid(cj + " has a negative v_eq");
  st.lambda_ref[j] = r.finite(cj + " lambda_ref");
  for (long k = 0; k < ns; ++k) {
    st.m(k, j) = r.finite(cj + " amount of " + st.species[k]);
    if (st.m(k, j) < 0)
      r.invalid(cj + " has a negative amount of " + st.species[k] + " (" + hex(st.m(k, j)) + ")");
  }
  const long nf = r.integer_in(4, kMaxFacesPerCell, cj + " face count");
  for (long q = 0; q < nf; ++q) {
    const long kind = r.integer();
    const long n = r.integer();
    if (kind < 0 || kind > 3 || n < 3 || n > 1000) r.fail("bad face record in cell " + std::to_string(j));
    std::vector<int> loop(n);
    for (long i = 0; i < n; ++i) loop[i] = static_cast<int>(r.integer_in(0, nv - 1, cj + " vertex"));
    p.cells[j].push_back(std::move(loop));
    p.kinds[j].push_back(static_cast<FaceKind>(kind));
  }
}

// The scene text and the closing "end".
std::string read_scene_text(Reader& r, long cap) {
  r.expect("scene");
  const long lines = r.integer_in(0, cap, "scene line count");
  r.rest_of_line();
  std::string scene, l;
  for (long i = 0; i < lines; ++i) {
    if (!std::getline(r.in, l)) r.fail("truncated scene text");
    scene += l + (i + 1 < lines ? "\n" : "");
  }
  ++r.line;
  r.next_line();
  if (r.cur != "end") r.fail("missing 'end' (truncated checkpoint?)");
  return scene;
}

}  // namespace

Checkpoint read_checkpoint(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ReadError(path + ": cannot open for reading");
  std::string first;
  if (!std::getline(f, first) || (first != kMagic && first != kMagicV1))
    throw ReadError(path + ":1: not a turingvertex checkpoint (or a format this version does not know)");
  // Every count is bounded by what the file can hold (a number takes at least 2 bytes), so a
  // corrupted count cannot make the reader allocate more than a few times the file's size.
  std::error_code ec;
  const auto fsize = std::filesystem::file_size(path, ec);
  const long cap =
      ec ? 1000000000L : static_cast<long>(std::min<std::uintmax_t>(fsize, 4000000000ULL) / 2 + 1);
  Reader r{f, path};
  Checkpoint cp;
  const std::string w = read_clock(r, first == kMagic, cp.clock);
  if (w != "next_id") r.fail("expected 'next_id', found '" + w + "'");
  const long next_id = r.integer_in(0, std::numeric_limits<long>::max() / 2, "next_id");
  const int next_id_line = r.line;  // checked against the ids below, reported at its own line
  r.expect("vertices");
  const long nv = r.integer_in(0, std::min(cap / 3, 100000000L), "vertex count");
  PolyTissue p;
  p.points.resize(nv);
  for (long v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k) p.points[v][k] = r.finite("vertex " + std::to_string(v) + " coordinate");
  const std::vector<std::string> species = read_species(r);
  const auto ns = static_cast<long>(species.size());
  r.expect("cells");
  const long nc = r.integer_in(1, std::min(cap / (4 + ns), 10000000L), "cell count");
  CellState st;
  st.species = species;
  st.resize(static_cast<int>(nc));
  p.cells.resize(nc);
  p.kinds.resize(nc);
  std::set<std::int64_t> ids;
  for (long j = 0; j < nc; ++j) read_cell(r, j, nv, ids, st, p);
  const std::int64_t max_id = ids.empty() ? -1 : *ids.rbegin();
  if (next_id <= max_id)
    throw InvalidInput(path + ":" + std::to_string(next_id_line) + ": next_id = " + std::to_string(next_id) +
                       " is not above the largest cell id " + std::to_string(max_id) +
                       " (new cells would reuse ids)");
  const std::string scene = read_scene_text(r, cap);
  cp.tissue = Tissue::from_polys(p, path);
  // from_polys numbers cells in the given order: the state follows unchanged
  cp.tissue.state = st;
  cp.tissue.state.next_id = next_id;
  cp.scene = scene;
  return cp;
}

}  // namespace tv
