// Every door checks what comes in (issue 11 §4): each case a mutation fuzzer found on the old
// main, asserted by the error type and the place named in the message; plus write failures
// (exit 3), a run that fails mid-way (summary.json "failed"), and the render overflows.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <climits>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <sstream>

#include "geometry/builders.h"
#include "render/colormap.h"
#include "src/analysis/morphology.h"
#include "src/cli.h"
#include "src/run/run.h"
#include "tests/test_files.h"
#include "tests/fuzz/fuzz_readers.h"

namespace fs = std::filesystem;
using namespace tv;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string tmp_dir() {
  static const std::string d =
      (fs::temp_directory_path() / ("tv_readers_" + std::to_string(::getpid()))).string();
  fs::create_directories(d);
  return d;
}

int run_cli(const std::string& args) {
  const std::string cmd = std::string(TV_BINARY) + " " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// A small vesicle with concentrations, and a clock, as the run writes them.
struct CheckpointCase {
  Tissue t;
  RunClock clk;
  CheckpointCase() {
    t = Tissue::from_polys(build_vesicle(8, 3), "vesicle");
    chem::Turing turing{chem::Params{}};
    turing.initialise(t, 7);
    clk.t = 2;
    clk.next_output = 2;
    clk.next_output_t = 2;
    std::ostringstream rs;
    rs << std::mt19937_64(5);
    clk.rng_state = rs.str();
  }
  std::string write(const std::string& name) const {
    const std::string p = tmp_dir() + "/" + name + ".tvc";
    write_checkpoint(p, t, clk, "[run]\n");
    return p;
  }
};

// The message of the exception `f` throws as E (a test failure when it throws nothing or another type).
template <class E, class F>
std::string refusal(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return {};
  }
  ADD_FAILURE() << "accepted";
  return {};
}

}  // namespace

TEST(Readers, CheckpointRefusesWhatTheRunCannotUse) {
  {
    const CheckpointCase ok;
    const std::string p = ok.write("ok");
    const Checkpoint cp = read_checkpoint(p);
    EXPECT_EQ(cp.tissue.num_cells(), 8);
    EXPECT_EQ(run_cli("check " + p), 0);
  }
  struct Bad {
    const char* name;
    std::function<void(CheckpointCase&)> edit;
    const char* says;
  };
  const std::vector<Bad> bad = {
      {"mass_nan", [](CheckpointCase& c) { c.t.state.m(0, 3) = kNaN; }, "cell 3 amount of A is nan"},
      {"mass_negative", [](CheckpointCase& c) { c.t.state.m(1, 2) = -0.5; },
       "cell 2 has a negative amount of I"},
      {"time_nan", [](CheckpointCase& c) { c.clk.t = kNaN; }, "time is nan"},
      {"time_negative", [](CheckpointCase& c) { c.clk.t = -1; }, "time is negative"},
      {"next_id_zero", [](CheckpointCase& c) { c.t.state.next_id = 0; },
       "next_id = 0 is not above the largest cell id 7"},
      {"duplicate_id", [](CheckpointCase& c) { c.t.state.id[5] = c.t.state.id[1]; },
       "cell 5 has id 1, used by an earlier cell"},
      // format 2: every random stream is an "extra rng.<purpose>" line (docs/random.md)
      {"rng_garbage", [](CheckpointCase& c) { c.clk.extra["rng.turing.init"] = "hello 12 13"; },
       "rng.turing.init: not a random-number generator state"},
      {"rng_short",
       [](CheckpointCase& c) {
         std::ostringstream o;
         o << std::mt19937_64(5489);
         c.clk.extra["rng.growth.noise"] = o.str().substr(0, o.str().size() / 2);
       },
       "an mt19937_64 state has 313 words"},
      {"next_output_int_max", [](CheckpointCase& c) { c.clk.next_output = INT_MAX; },
       "next_output = 2147483647 is out of range"},
      {"v_eq_inf", [](CheckpointCase& c) { c.t.state.v_eq[0] = std::numeric_limits<double>::infinity(); },
       "cell 0 v_eq is inf"},
      {"vertex_nan", [](CheckpointCase& c) { c.t.X(1, 4) = kNaN; }, "vertex 4 coordinate is nan"},
      {"adaptive_step_negative", [](CheckpointCase& c) { c.clk.extra["turing.adaptive_step"] = "-0x1p-3"; },
       "turing.adaptive_step"},
  };
  for (const auto& b : bad) {
    CheckpointCase c;
    b.edit(c);
    const std::string p = c.write(b.name);
    const std::string msg = refusal<InvalidInput>([&] { read_checkpoint(p); });
    EXPECT_NE(msg.find(p + ":"), std::string::npos) << b.name << ": the message names no file:line: " << msg;
    EXPECT_NE(msg.find(b.says), std::string::npos) << b.name << ": " << msg;
    if (b.name == std::string("mass_nan")) {  // one process is enough
      EXPECT_EQ(run_cli("check " + p), 1) << b.name;
    }
  }
}

TEST(Readers, Mt19937StateTextFailsLoudly) {
  std::mt19937_64 e(42);
  e.discard(1000);
  std::ostringstream s;
  s << e;
  std::string why;
  auto back = rnd::parse_mt19937_64(s.str(), &why);
  ASSERT_TRUE(back.has_value()) << why;
  EXPECT_EQ((*back)(), e());
  EXPECT_FALSE(rnd::parse_mt19937_64("", &why));
  EXPECT_FALSE(rnd::parse_mt19937_64(s.str() + " 7", &why));
  EXPECT_NE(why.find("313 words, found 314"), std::string::npos) << why;
  std::string zeros;
  for (int i = 0; i < 312; ++i) zeros += "0 ";
  EXPECT_FALSE(rnd::parse_mt19937_64(zeros + "5", &why));
  EXPECT_NE(why.find("all zero"), std::string::npos) << why;
  const std::string text = s.str();
  EXPECT_FALSE(
      rnd::parse_mt19937_64(text.substr(0, text.rfind(' ')) + " 313", &why));  // index past the state
  EXPECT_FALSE(rnd::parse_mt19937_64(text.substr(0, text.rfind(' ')) + " -1", &why));
}

TEST(Readers, VtuCountsAreBoundedByTheFile) {
  const fuzz::Seeds s = fuzz::make_seeds(tmp_dir() + "/vtu_seeds");
  const std::string doc = s.vtu;
  const auto faces = doc.find("Name=\"faces\"");
  ASSERT_NE(faces, std::string::npos);
  const auto body = doc.find('>', faces) + 1;
  const auto first_end = doc.find_first_of(" \n", doc.find_first_not_of(" \n", body));
  const std::string billion = doc.substr(0, body) + "\n1000000000" + doc.substr(first_end);
  const std::string p = tmp_dir() + "/billion.vtu";
  fuzz::write_text(p, billion);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string msg = refusal<ReadError>([&] { read_vtu(p); });
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  EXPECT_NE(msg.find("cell 0 declares 1000000000 faces"), std::string::npos) << msg;

  auto with = [&](const std::string& from, const std::string& to) {
    std::string d = doc;
    const auto at = d.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    d.replace(at, from.size(), to);
    fuzz::write_text(p, d);
    return p;
  };
  EXPECT_NE(refusal<InvalidInput>([&] {
              read_vtu(with("NumberOfCells=\"8\"", "NumberOfCells=\"99999999999\""));
            }).find("NumberOfCells = 99999999999 is out of range"),
            std::string::npos);
  EXPECT_NE(refusal<ReadError>([&] {
              read_vtu(with("NumberOfPoints=\"", "NumberOfPoints=\"x"));
            }).find("NumberOfPoints"),
            std::string::npos);
  EXPECT_NE(refusal<InvalidInput>([&] {
              read_vtu(with("NumberOfComponents=\"3\"", "NumberOfComponents=\"-3\""));
            }).find("NumberOfComponents"),
            std::string::npos);
  // a NaN in the cell data is refused with the array's name
  const auto conc = doc.find("Name=\"conc_A\"");
  ASSERT_NE(conc, std::string::npos);
  std::string d = doc;
  const auto v0 = d.find_first_not_of(" \n", d.find('>', conc) + 1);
  d.replace(v0, d.find_first_of(" \n", v0) - v0, "nan");
  fuzz::write_text(p, d);
  EXPECT_NE(refusal<InvalidInput>([&] { read_vtu(p); }).find("array 'conc_A' value 0 is not finite"),
            std::string::npos);
}

TEST(Readers, SceneStepsMustAdvanceTheClock) {
  using scene::Scene;
  const std::string base = "[run]\nt_end = 10\n[mechanics]\n";
  auto msg = [&](const std::vector<std::string>& sets) {
    return refusal<InvalidInput>([&] { Scene::parse(base, "s.toml", sets); });
  };
  EXPECT_NE(msg({"run.dt=0"}).find("run.dt = 0 is out of range: must be finite and > 0"), std::string::npos);
  EXPECT_NE(msg({"run.dt=1e-300"}).find("run.dt = 1e-300 is too small"), std::string::npos);
  EXPECT_NE(msg({"mechanics.dt=1e-20"}).find("mechanics.dt = 1e-20 is too small"), std::string::npos);
  EXPECT_NE(msg({"output.every=1e-9"}).find("asks for 1e+10 outputs"), std::string::npos);
  EXPECT_NE(msg({"run.t_end=nan"}).find("run.t_end"), std::string::npos);
  EXPECT_NE(msg({"run.t_end=inf"}).find("run.t_end"), std::string::npos);
  EXPECT_NE(msg({"mechanics.eta_c=0"}).find("must be finite and > 0"), std::string::npos);
  // the exclusive bound is exactly 0: any positive value is in range
  EXPECT_NO_THROW(Scene::parse(base, "s.toml", {"mechanics.eta_c=1e-301"}));
  // a stage that sets a step too small is refused when it is applied, naming the stage's line
  Scene s = Scene::parse(base + "\n[[stage]]\nt = 1\n[stage.set]\n\"run.dt\" = 1e-200\n", "s.toml");
  const std::string m = refusal<InvalidInput>([&] { s.apply(s.stages()[0]); });
  EXPECT_NE(m.find("s.toml:5: [[stage]] set: run.dt = 1e-200 is too small"), std::string::npos) << m;
}

TEST(Readers, InitCsvRefusesNonIntegerIdsAndNonFiniteValues) {
  const Tissue t = Tissue::from_polys(build_vesicle(8, 3), "vesicle");
  const std::string p = tmp_dir() + "/init.csv";
  auto refused = [&](const std::string& row) {
    std::string text = "id,A,I\n";
    for (int j = 0; j < t.num_cells(); ++j)
      text += (j == 3 ? row : std::to_string(t.state.id[j]) + ",0.5,0.1") + "\n";
    fuzz::write_text(p, text);
    return fuzz::load_csv(p, t) == fuzz::Outcome::Refused;
  };
  EXPECT_FALSE(refused("3,0.5,0.1"));
  for (const char* row : {"nan,0.5,0.1", "1e300,0.5,0.1", "-inf,0.5,0.1", "3.5,0.5,0.1", "3,nan,0.1",
                          "3,0.5,-1", "3,0.5,inf", "3,0.5", "3,x,0.1"})
    EXPECT_TRUE(refused(row)) << row;
}

TEST(Readers, MorphologyRefusesANanQuantile) {
  analysis::MorphologyParams p;
  p.base_quantile = kNaN;
  EXPECT_THROW(analysis::validate(p), InvalidInput);
  p.base_quantile = 0.5;
  p.height_threshold = -1;
  EXPECT_THROW(analysis::validate(p), InvalidInput);
  EXPECT_NO_THROW(analysis::validate(analysis::MorphologyParams{}));
}

TEST(Readers, CommandLineOptionsRefuseNanInfAndHugeValues) {
  // the numeric option check, in-process (CLI11's Range lets NaN through)
  auto parses = [](const std::string& value, CLI::Validator v) {
    CLI::App app;
    double x = 0;
    app.add_option("--x", x)->check(v);
    return tv::cli::parse(app, {"--x", value}) < 0;
  };
  EXPECT_TRUE(parses("0.5", tv::cli::finite_in(0, 1)));
  EXPECT_TRUE(parses("0", tv::cli::finite_in(0, 1)));
  EXPECT_FALSE(parses("0", tv::cli::finite_in(0, 1, true)));
  for (const char* v : {"nan", "-nan", "inf", "-inf", "1e400", "2", "-1", "x", ""})
    EXPECT_FALSE(parses(v, tv::cli::finite_in(0, 1))) << v;
  // the commands (one process each: the cases the fuzzer found)
  (void)fuzz::make_seeds(tmp_dir() + "/cli_seeds");
  const std::string tvc = tmp_dir() + "/cli_seeds/seed.tvc", obj = tmp_dir() + "/cli_seeds/seed.obj";
  EXPECT_EQ(run_cli("analyze " + tvc + " --base-quantile nan"), 2);  // was a segfault
  EXPECT_EQ(run_cli("render " + obj + " -o " + tmp_dir() + "/x.png --supersample 100000"), 2);
  EXPECT_EQ(run_cli("bench geometry " + obj + " --repeat 99999999999"), 2);
  EXPECT_EQ(run_cli("generate sheet --cells 2000000000 -o " + tmp_dir() + "/g.obj"), 1);
  EXPECT_EQ(run_cli("run default --set run.dt=0 --out " + tmp_dir() + "/dt0 --quiet"), 1);  // ran forever
}

TEST(Readers, WriteFailuresAreExitCode3) {
  // a run folder that cannot be created (no one may create folders in /proc)
  EXPECT_EQ(run_cli("run default --out /proc/tv_cannot_write --quiet"), 3);
  (void)fuzz::make_seeds(tmp_dir() + "/w_seeds");
  EXPECT_EQ(run_cli("render " + tmp_dir() + "/w_seeds/seed.obj -o /proc/tv_cannot_write/x.png --size 40x30"),
            3);
  EXPECT_THROW(write_file_atomic("/proc/tv_cannot_write/x.txt", "x"), WriteError);
}

// write_file_atomic (summary.json, the CSVs, checkpoints): the new content replaces the old with
// no temporary file left; a failing write leaves the old file intact, removes its temporary file
// and names the path and the failing step.
TEST(Readers, WriteFileAtomicKeepsTheOldFileOnFailure) {
  const std::string dir = tmp_dir() + "/atomic";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string file = dir + "/summary.json";
  auto files_in = [&] {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  };
  write_file_atomic(file, "old");
  write_file_atomic(file, "new content");
  EXPECT_EQ(tv::test::slurp(file), "new content");
  EXPECT_EQ(files_in(), std::vector<std::string>{"summary.json"});
  {  // the parent is a file
    const std::string bad = file + "/x.csv";
    try {
      write_file_atomic(bad, "x");
      FAIL() << "wrote below a file";
    } catch (const WriteError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(bad + ": cannot write the file (open ", 0), 0u) << m;
      EXPECT_NE(m.find("Not a directory"), std::string::npos) << m;
    }
    EXPECT_EQ(tv::test::slurp(file), "new content");
  }
  {  // the final name is a folder: open, write and fsync succeed, the rename fails; the
     // temporary file is removed
    fs::create_directories(dir + "/sub/inside");
    try {
      write_file_atomic(dir + "/sub", "x");
      FAIL() << "renamed onto a folder";
    } catch (const WriteError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(dir + "/sub: cannot write the file (rename onto the final name: ", 0), 0u) << m;
    }
    fs::remove_all(dir + "/sub");
    EXPECT_EQ(files_in(), std::vector<std::string>{"summary.json"});
  }
  if (::geteuid() != 0) {  // a read-only folder (root writes into it anyway)
    fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
    try {
      write_file_atomic(file, "newer", "the checkpoint");
      ADD_FAILURE() << "wrote into a read-only folder";
    } catch (const WriteError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(file + ": cannot write the checkpoint (open ", 0), 0u) << m;
      EXPECT_NE(m.find("Permission denied"), std::string::npos) << m;
    }
    fs::permissions(dir, fs::perms::owner_all);
    EXPECT_EQ(tv::test::slurp(file), "new content");
    EXPECT_EQ(files_in(), std::vector<std::string>{"summary.json"});
  }
  fs::remove_all(dir);
}

TEST(Readers, ARunThatThrowsMidwayStillWritesSummaryFailed) {
  // growth.mode = activator without a [turing] section: growth refuses at its first step,
  // inside the run loop (InvalidInput)
  scene::Scene sc = scene::Scene::parse(
      "[run]\nt_end = 0.05\ndt = 0.01\n[tissue]\nkind = \"sheet\"\ncells = 12\n[growth]\nmode = "
      "\"activator\"\n"
      "[output]\nevery = 0.05\nvtu = false\ncells = false\nadjacency = false\n",
      "mid.toml");
  RunOptions opt;
  opt.out_dir = tmp_dir() + "/midrun";
  opt.quiet = true;
  opt.overwrite = true;
  const RunResult r = run_scene(sc, opt);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.error.find("growth.mode = \"activator\" needs a species"), std::string::npos) << r.error;
  const std::string summary = fuzz::read_text(opt.out_dir + "/summary.json");
  EXPECT_NE(summary.find("\"status\": \"failed\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("needs a species"), std::string::npos) << summary;
}

TEST(Readers, SplitIntegratorTakesAnyNumberOfSpecies) {
  // the split integrator's work arrays were double[8]: 10 species wrote past them
  Tissue t = Tissue::from_polys(build_vesicle(8, 3), "vesicle");
  chem::Params p;
  p.model = "diffusion";
  p.integrator = "split";
  p.init = "constant";
  p.init_mean.clear();
  for (int k = 0; k < 10; ++k) p.init_mean["S" + std::to_string(k)] = 0.1 * (k + 1);
  chem::Turing turing(p);
  turing.initialise(t, 1);
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  const Eigen::VectorXd before = t.state.m.rowwise().sum();
  turing.advance(t, g, 0.01);
  ASSERT_EQ(t.state.m.rows(), 10);
  // pure transport conserves each species' total
  const Eigen::VectorXd after = t.state.m.rowwise().sum();
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(after[k], before[k], 1e-10 * before[k]) << k;
}

TEST(Readers, CategoricalColoursOfHugeIds) {
  using namespace tv::render;
  ColorScale s;
  s.kind = ColorMapKind::Categorical;
  s.lo = 0, s.hi = 1;
  EXPECT_EQ(s.map(1e300), kNoDataColour);
  EXPECT_EQ(s.map(-9.3e18), kNoDataColour);
  const RGB c = categorical(std::numeric_limits<std::int64_t>::min());  // was -INT64_MIN (overflow)
  for (float x : c) EXPECT_TRUE(x >= 0 && x <= 1);
  // (a huge --supersample is refused by the command line; the renderer clamps it before
  // multiplying: a render at the clamp costs ~40M samples, too much for a unit test)
}
