// Mutation fuzzing of every reader (docs/robustness.md). For each reader — mesh import (OBJ),
// VTU, checkpoint, scene TOML, initial-concentration CSV — seed inputs written by the project
// itself are mutated deterministically (bit flips, numbers replaced by nan/inf/-1/1e308/huge
// integers or shifted by one, truncation, lines duplicated/deleted/swapped, numbers copied over
// other numbers) and each mutant must either load into a valid state or be refused with
// ReadError / InvalidInput (tests/fuzz/fuzz_readers.h). Every committed corpus file and every
// input that once failed (tests/fuzz/corpus/<reader>/, tests/fuzz/regressions/<reader>/) is
// run too.
//
// Iterations per reader: TV_FUZZ_ITERS (default 150 in Release, 25 in sanitizer/Debug builds,
// a few seconds in all). TV_FUZZ_SEED changes the mutation stream. A mutant that fails is
// saved to fuzz_failures/<reader>/ in the working directory (copy it into
// tests/fuzz/regressions/<reader>/ once fixed); a crash leaves the input in the work file
// printed at the start of each test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include "tests/fuzz/fuzz_readers.h"

namespace fs = std::filesystem;
using namespace tv;
using tv::fuzz::Outcome;

namespace {

#if defined(__SANITIZE_ADDRESS__) || !defined(NDEBUG)
constexpr long kDefaultIters = 25;
#else
constexpr long kDefaultIters = 150;
#endif

long env_long(const char* name, long def) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtol(v, nullptr, 10) : def;
}

std::string work_dir() {
  static const std::string d =
      (fs::temp_directory_path() / ("tv_fuzz_" + std::to_string(::getpid()))).string();
  fs::create_directories(d);
  return d;
}

const fuzz::Seeds& seeds() {
  static const fuzz::Seeds s = fuzz::make_seeds(work_dir() + "/seeds");
  return s;
}

// One reader under test: the extension of its files and how to feed it a file.
struct Reader {
  std::string name, ext;
  std::function<Outcome(const std::string& path)> load;
};

Reader reader(const std::string& name) {
  if (name == "obj") return {name, ".obj", fuzz::load_obj};
  if (name == "vtu" || name == "vtu_binary") return {name, ".vtu", fuzz::load_vtu};
  if (name == "vtk") return {name, ".vtk", fuzz::load_vtu};
  if (name == "checkpoint") return {name, ".tvc", fuzz::load_checkpoint};
  if (name == "scene")
    return {name, ".toml", [](const std::string& p) { return fuzz::load_scene(fuzz::read_text(p)); }};
  return {name, ".csv", [](const std::string& p) { return fuzz::load_csv(p, seeds().tissue); }};
}

std::string seed_text(const std::string& name) {
  const fuzz::Seeds& s = seeds();
  if (name == "obj") return s.obj;
  if (name == "vtu") return s.vtu;
  if (name == "vtu_binary") return s.vtu_binary;
  if (name == "vtk") return s.vtk_legacy;
  if (name == "checkpoint") return s.checkpoint;
  if (name == "scene") return s.scene;
  return s.csv;
}

// Feeds one input; returns an empty string, or what went wrong.
std::string feed(const Reader& r, const std::string& path, Outcome* outcome = nullptr) {
  try {
    const Outcome o = r.load(path);
    if (outcome) *outcome = o;
    return {};
  } catch (const fuzz::Violation& v) {
    return std::string("invalid data accepted: ") + v.what();
  } catch (const std::exception& e) {
    return std::string("unexpected exception (not ReadError/InvalidInput): ") + e.what();
  }
}

void fuzz_reader(const std::string& name) {
  const Reader r = reader(name);
  const long iters = env_long("TV_FUZZ_ITERS", kDefaultIters);
  const auto seed = static_cast<std::uint64_t>(env_long("TV_FUZZ_SEED", 1));
  const std::string base = seed_text(name);
  ASSERT_FALSE(base.empty());
  const std::string work = work_dir() + "/current_" + name + r.ext;
  std::printf("[fuzz %s] %ld mutants, seed %llu, work file %s\n", name.c_str(), iters,
              static_cast<unsigned long long>(seed), work.c_str());
  // the unmutated seed loads
  fuzz::write_text(work, base);
  Outcome o0 = Outcome::Refused;
  ASSERT_EQ(feed(r, work, &o0), "");
  ASSERT_EQ(o0, Outcome::Loaded) << "the seed " << name << " input does not load";

  fuzz::Mutator m(seed * 0x9E3779B97F4A7C15ULL + std::hash<std::string>{}(name));
  long loaded = 0, refused = 0, failed = 0;
  double slowest = 0;
  for (long i = 0; i < iters; ++i) {
    const std::string input = m.mutate(base);
    fuzz::write_text(work, input);
    const auto t0 = std::chrono::steady_clock::now();
    Outcome o = Outcome::Refused;
    const std::string err = feed(r, work, &o);
    slowest = std::max(slowest, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (!err.empty()) {
      ++failed;
      const fs::path dir = fs::path("fuzz_failures") / name;
      fs::create_directories(dir);
      const fs::path keep = dir / ("mutant_" + std::to_string(seed) + "_" + std::to_string(i) + r.ext);
      fuzz::write_text(keep.string(), input);
      ADD_FAILURE() << name << " mutant " << i << ": " << err << " (input saved to " << fs::absolute(keep)
                    << ")";
      if (failed >= 5) break;
      continue;
    }
    (o == Outcome::Loaded ? loaded : refused)++;
  }
  std::printf("[fuzz %s] %ld loaded, %ld refused, %ld failed; slowest input %.3f s\n", name.c_str(), loaded,
              refused, failed, slowest);
  // a hang shows as a test timeout; a reader this slow on a 8-cell input is a finding too
  EXPECT_LT(slowest, 20.0) << name << ": one input took " << slowest << " s";
  fs::remove(work);
}

// Every file under tests/fuzz/<kind>/<reader>/ must load validly or be refused.
void replay(const std::string& kind, const std::string& name) {
  const Reader r = reader(name);
  const fs::path dir = fs::path(TV_SOURCE_DIR) / "tests" / "fuzz" / kind / name;
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " does not exist";
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file() || e.path().filename().string()[0] == '.') continue;
    // copied with the reader's extension (assimp and the VTU reader look at it)
    const std::string work = work_dir() + "/replay_" + std::to_string(n++) + r.ext;
    fs::copy_file(e.path(), work, fs::copy_options::overwrite_existing);
    EXPECT_EQ(feed(r, work), "") << e.path();
    fs::remove(work);
  }
  EXPECT_GT(n, 0) << "no files in " << dir;
}

}  // namespace

TEST(Fuzz, ObjImport) { fuzz_reader("obj"); }
TEST(Fuzz, Vtu) { fuzz_reader("vtu"); }
TEST(Fuzz, VtuBinary) { fuzz_reader("vtu_binary"); }
TEST(Fuzz, VtkLegacy) { fuzz_reader("vtk"); }
TEST(Fuzz, Checkpoint) { fuzz_reader("checkpoint"); }
TEST(Fuzz, Scene) { fuzz_reader("scene"); }
TEST(Fuzz, InitCsv) { fuzz_reader("csv"); }

TEST(FuzzCorpus, ObjImport) { replay("corpus", "obj"); }
TEST(FuzzCorpus, Vtu) { replay("corpus", "vtu"); }
TEST(FuzzCorpus, Checkpoint) { replay("corpus", "checkpoint"); }
TEST(FuzzCorpus, Scene) { replay("corpus", "scene"); }
TEST(FuzzCorpus, InitCsv) { replay("corpus", "csv"); }

TEST(FuzzRegressions, ObjImport) { replay("regressions", "obj"); }
TEST(FuzzRegressions, Vtu) { replay("regressions", "vtu"); }
TEST(FuzzRegressions, Checkpoint) { replay("regressions", "checkpoint"); }
TEST(FuzzRegressions, Scene) { replay("regressions", "scene"); }
TEST(FuzzRegressions, InitCsv) { replay("regressions", "csv"); }

// The mutator is deterministic (a failure found in CI is reproducible from its index).
TEST(Fuzz, MutatorIsDeterministic) {
  fuzz::Mutator a(5), b(5), c(6);
  const std::string s = seeds().checkpoint;
  std::string xa, xb, xc;
  for (int i = 0; i < 20; ++i) {
    xa = a.mutate(s);
    xb = b.mutate(s);
    xc = c.mutate(s);
  }
  EXPECT_EQ(xa, xb);
  EXPECT_NE(xa, xc);
}
