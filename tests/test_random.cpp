// Independent random streams (geometry/random_stream.h, docs/random.md): the initial
// concentrations are not a function of the cell positions, and no two purposes see the same
// numbers. Before the streams, turing.init = "uniform" drew from mt19937_64(run.seed), the
// builders' own stream, and corr(rho_A, z) was 0.99 on a built vesicle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <unordered_set>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/random_stream.h"
#include "src/random/random.h"
#include "src/turing/turing.h"

namespace fs = std::filesystem;
using namespace tv;

namespace {

#if defined(__SANITIZE_ADDRESS__) || !defined(NDEBUG)
constexpr int kCells = 80;  // sanitizer / Debug builds: the builders are slow there
#else
constexpr int kCells = 200;
#endif

double corr(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= n, mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// The initial rho_A and rho_I (turing.init = "uniform") against the cells' x, y, z, azimuth,
// radius (about the tissue's centre) and index: the largest |corr|, naming it in `worst_name`.
// `shared` (the old scheme, for contrast): the start drawn from the builder's own stream.
double max_corr(const Tissue& tissue, std::uint64_t seed, const char* shared, std::string& worst_name) {
  Tissue t = tissue;
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  chem::Turing tur(chem::Params{});
  EXPECT_EQ(tur.params().init, "uniform");
  if (shared) {
    std::mt19937_64 rng = rnd::stream(seed, shared);
    tur.randomise(t, g, rng);
  } else {
    tur.initialise(t, g, seed);
  }
  const int n = t.num_cells();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int j = 0; j < n; ++j) centre += g.cell_centroid.col(j);
  centre /= n;
  std::vector<std::pair<std::string, std::vector<double>>> q = {
      {"x", {}}, {"y", {}}, {"z", {}}, {"azimuth", {}}, {"radius", {}}, {"index", {}}};
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d c = g.cell_centroid.col(j) - centre;
    q[0].second.push_back(c.x());
    q[1].second.push_back(c.y());
    q[2].second.push_back(c.z());
    q[3].second.push_back(std::atan2(c.y(), c.x()));
    q[4].second.push_back(c.norm());
    q[5].second.push_back(j);
  }
  double worst = 0;
  for (int s = 0; s < t.state.m.rows(); ++s) {
    std::vector<double> rho(n);
    for (int j = 0; j < n; ++j) rho[j] = t.state.m(s, j) / g.cell_volume[j];
    for (const auto& [name, v] : q) {
      const double r = corr(rho, v);
      if (std::abs(r) > worst) {
        worst = std::abs(r);
        worst_name = "corr(rho_" + t.state.species[s] + ", " + name + ") = " + std::to_string(r);
      }
    }
  }
  return worst;
}

// Each |corr| within 4 standard errors (1/sqrt(N), the s.e. of the correlation of independent
// samples) of 0. When `can_fail`, also checks that the test can fail: the same tissue started
// from the builder's own stream (what turing.init did before the streams) is far outside the
// bound (sheet and vesicle; the aggregate's builder consumes its stream so that the old shared
// start happened to be uncorrelated there: measured 0.10 at N = 400).
void check_uncorrelated(const Tissue& tissue, std::uint64_t seed, const std::string& kind,
                        const std::string& what, bool can_fail) {
  const double bound = 4.0 / std::sqrt(static_cast<double>(tissue.num_cells()));
  std::string name, shared_name;
  const double now = max_corr(tissue, seed, nullptr, name);
  const std::string builder = "builder." + kind;
  const double before = max_corr(tissue, seed, builder.c_str(), shared_name);
  EXPECT_LT(now, bound) << what << ": " << name << " with N = " << tissue.num_cells() << " cells";
  if (can_fail && kind != "aggregate") {
    EXPECT_GT(before, bound) << what << ": the shared-stream start should be correlated (" << shared_name
                             << ")";
  }
  std::cout << "[ info ] " << what << " (N = " << tissue.num_cells() << ", bound " << bound
            << "): max |corr| " << now << " [" << name << "]; shared stream (before): " << before << " ["
            << shared_name << "]\n";
}

using Builder = PolyTissue (*)(int, std::uint64_t, CellOrder);
struct Kind {
  const char* name;
  Builder build;
};
const Kind kKinds[] = {{"sheet", build_sheet}, {"vesicle", build_vesicle}, {"aggregate", build_aggregate}};
constexpr std::uint64_t kSeed = 1;

// Built once for both tests (the builders are the expensive part), numbered in both orders:
// the shared-stream start was a smooth function of position in the seeds' order (the contrast
// that shows the test can fail); the builders' default order is spatial.
const CellOrder kOrders[] = {CellOrder::Seeds, CellOrder::Spatial};
const char* order_name(int o) { return o == 0 ? "" : " (spatial order)"; }
const Tissue& built(int k, int o) {
  static std::vector<Tissue> cache;
  if (cache.empty())
    for (const CellOrder order : kOrders)
      for (const Kind& kind : kKinds) cache.push_back(Tissue::from_polys(kind.build(kCells, kSeed, order)));
  return cache[static_cast<std::size_t>(o) * 3 + k];
}

}  // namespace

// The builder and the chemistry start take the same run.seed; their streams are unrelated.
TEST(RandomStreams, InitialConcentrationsAreUncorrelatedWithBuiltPositions) {
  for (int o = 0; o < 2; ++o)
    for (int k = 0; k < 3; ++k)
      check_uncorrelated(built(k, o), kSeed, kKinds[k].name, kKinds[k].name + std::string(order_name(o)), o == 0);
}

// A mesh the builder made with seed S, exported and imported back, then started with run.seed = S.
TEST(RandomStreams, InitialConcentrationsAreUncorrelatedOnAnImportedBuiltMesh) {
  const fs::path dir = fs::temp_directory_path() / ("tv_test_random_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (int o = 0; o < 2; ++o)
    for (int k = 0; k < 3; ++k) {
      const std::string path = (dir / (std::string(kKinds[k].name) + std::to_string(o) + ".obj")).string();
      export_obj(path, built(k, o).topo, built(k, o).X);
      const Tissue imported = Tissue::from_polys(import_tissue(path), path);
      ASSERT_EQ(imported.num_cells(), built(k, o).num_cells());
      check_uncorrelated(imported, kSeed, kKinds[k].name,
                         std::string("imported ") + kKinds[k].name + order_name(o), o == 0);
    }
  fs::remove_all(dir);
}

// Every purpose in use (and a few more) under several seeds: the first 10^4 draws of all
// streams are pairwise distinct values (64-bit draws: a chance coincidence among 1.4e6 values
// has probability ~5e-8), so no stream repeats another or a window of it. The old scheme's
// mt19937_64(seed) streams are in the pool too: no purpose's stream is one of them.
TEST(RandomStreams, DistinctPurposesNeverShareNumbers) {
  const std::vector<std::string> purposes = {"builder.sheet",
                                             "builder.vesicle",
                                             "builder.aggregate",
                                             "turing.init",
                                             "tissue.v_eq",
                                             "growth.noise",
                                             "stage.0.randomise",
                                             "stage.1.randomise",
                                             "stage.10.randomise",
                                             "continuum1d",
                                             "study.mechanics.perturb",
                                             "study.chemistry.perturb",
                                             "study.chemistry.growth",
                                             "",
                                             "a",
                                             "b"};
  const std::vector<std::uint64_t> seeds = {0, 1, 2, 1ull << 32, 9200000000000000000ull};
  const int draws = 10000;
  std::unordered_set<std::uint64_t> hashes;
  for (const auto& p : purposes)
    EXPECT_TRUE(hashes.insert(rnd::purpose_hash(p)).second) << "hash collision: " << p;
  std::vector<std::pair<std::uint64_t, std::string>> names;  // (first draw, stream) for messages
  std::vector<std::uint64_t> all;
  all.reserve((purposes.size() + 1) * seeds.size() * draws);
  auto pool = [&](std::mt19937_64 g, const std::string& name) {
    for (int i = 0; i < draws; ++i) all.push_back(g());
    names.emplace_back(all[all.size() - draws], name);
  };
  for (std::uint64_t s : seeds) {
    for (const auto& p : purposes) pool(rnd::stream(s, p), "'" + p + "' seed " + std::to_string(s));
    pool(std::mt19937_64(s), "mt19937_64(" + std::to_string(s) + ")");
  }
  std::vector<std::uint64_t> sorted = all;
  std::sort(sorted.begin(), sorted.end());
  const auto dup = std::adjacent_find(sorted.begin(), sorted.end());
  if (dup != sorted.end()) {
    std::string where;
    for (std::size_t i = 0; i < all.size(); ++i)
      if (all[i] == *dup) where += " " + names[i / draws].second + " draw " + std::to_string(i % draws) + ";";
    ADD_FAILURE() << "the value " << *dup << " is drawn by more than one stream:" << where;
  }
}

// The derivation is fixed: a (seed, purpose) gives the same first draw on every platform. The
// reference is this implementation's own output, recorded when the scheme was introduced
// (kSchemeVersion 1); a change here changes every run's numbers and must bump the version.
TEST(RandomStreams, DerivationIsStable) {
  std::mt19937_64 a = rnd::stream(1, "turing.init"), b = rnd::stream(1, "turing.init");
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a(), b());
  EXPECT_EQ(rnd::purpose_hash(""), 0xcbf29ce484222325ull);   // FNV-1a offset basis
  EXPECT_EQ(rnd::purpose_hash("a"), 0xaf63dc4c8601ec8cull);  // FNV-1a("a"), the published test vector
}

// Streams: made on first use, saved and restored exactly, garbage refused.
TEST(RandomStreams, StreamsContinueAfterSaveAndLoad) {
  rnd::Streams a(7);
  for (int i = 0; i < 5; ++i) a.get("growth.noise")();
  a.get("tissue.v_eq")();
  StateMap m;
  m["mechanics.rk_dt"] = "0x1p-3";  // other modules' keys are left alone
  a.save_state(m);
  EXPECT_EQ(m.count("rng.growth.noise"), 1u);
  EXPECT_EQ(m.count("mechanics.rk_dt"), 1u);
  rnd::Streams b(7);
  b.load_state(m);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.get("growth.noise")(), b.get("growth.noise")());
  EXPECT_EQ(a.get("tissue.v_eq")(), b.get("tissue.v_eq")());
  // a purpose first used after the restart starts at its beginning in both
  EXPECT_EQ(a.get("stage.0.randomise")(), rnd::stream(7, "stage.0.randomise")());
  m["rng.growth.noise"] = "12 34 garbage";
  EXPECT_THROW(b.load_state(m), InvalidInput);
  std::ostringstream s;
  s << rnd::stream(7, "x");
  m["rng.growth.noise"] = s.str() + " 5";  // trailing junk
  EXPECT_THROW(b.load_state(m), InvalidInput);
}
