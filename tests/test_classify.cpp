// The morphology classifier (src/analysis/classify.h) on synthetic shapes built by
// tests/synthetic_shapes.h from a 1000-cell builder vesicle (radius ~9 cell lengths): one shape
// per paper category, each classified as that category, plus the rules on hand-made measures
// (the boundaries: tubes vs rounded protrusions, the thick/thin diameter, the undulation index).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "geometry/geometry.h"
#include "geometry/io.h"
#include "src/analysis/analysis.h"
#include "src/analysis/classify.h"
#include "src/analysis/morphology.h"
#include "tests/synthetic_shapes.h"

using namespace tv;
using shapes::Bump;

namespace {

constexpr int kCells = 1000;

analysis::Morphology measure(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  return analysis::morphology(t.topo, g, analysis::mean_curvature(t.topo, t.X, g));
}

std::string describe(const analysis::Morphology& m, const analysis::Classification& c) {
  std::string s = std::string(analysis::class_name(c.cls)) + " (" + c.reason + "); base " +
                  std::to_string(m.base_radius) + ", undulation " + std::to_string(m.undulation) + ":";
  for (const auto& p : m.protrusions)
    s += " [length " + std::to_string(p.length) + ", diameter " + std::to_string(p.diameter) + ", tips " +
         std::to_string(p.tips) + "]";
  return s;
}

struct Shape {
  analysis::Morphology m;
  analysis::Classification c;
};
Shape shape(const std::vector<Bump>& bumps) {
  Shape s;
  s.m = measure(shapes::bumped_vesicle(bumps, kCells));
  s.c = analysis::classify(s.m);
  return s;
}

const Eigen::Vector3d X(1, 0, 0), Z(0, 0, 1);

}  // namespace

// One test (the 1000-cell vesicle is built once per process, and ctest runs each test alone).
TEST(Classify, SyntheticShapesGetThePapersCategories) {
  {  // SphereIsNone
    const Shape s = shape({});
    EXPECT_EQ(s.c.cls, analysis::MorphClass::none) << describe(s.m, s.c);
  }
  {  // NarrowTallBumpsAreThinTubes
    const Shape s = shape({{X, 7, 0.09}, {-X, 7, 0.09}, {Z, 7, 0.09}});
    EXPECT_EQ(s.c.cls, analysis::MorphClass::thin_tube) << describe(s.m, s.c);
    EXPECT_EQ(s.c.tubes, 3) << describe(s.m, s.c);
  }
  {  // WideTallBumpsAreThickTubes
    const Shape s = shape({{X, 14, 0.27}, {-X, 14, 0.27}});
    EXPECT_EQ(s.c.cls, analysis::MorphClass::thick_tube) << describe(s.m, s.c);
    EXPECT_EQ(s.c.tubes, 2) << describe(s.m, s.c);
  }
  {  // RoundBumpsAreProtrusions
    const Shape s = shape({{X, 3.5, 0.2}, {-X, 3.5, 0.2}, {Z, 3.5, 0.2}, {-Z, 3.5, 0.2}});
    EXPECT_EQ(s.c.cls, analysis::MorphClass::protrusion) << describe(s.m, s.c);
    EXPECT_EQ(s.c.tubes, 0) << describe(s.m, s.c);
  }
  {  // BranchedProtrusionIsProtrusion
    // a wide stalk with two peaks (as in tests/test_morphology.cpp, scaled to the larger vesicle)
    const Shape s = shape(
        {{X, 3, 0.4}, {Eigen::Vector3d(1, 0.45, 0), 3.5, 0.15}, {Eigen::Vector3d(1, -0.45, 0), 3.5, 0.15}});
    EXPECT_EQ(s.c.cls, analysis::MorphClass::protrusion) << describe(s.m, s.c);
    ASSERT_GE(s.m.protrusions.size(), 1u);
    EXPECT_GE(s.m.branched, 1) << describe(s.m, s.c);
  }
  {                                                      // RippleIsUndulation
    const Shape low = shape(shapes::ripple(0.9, 0.18));  // below the protrusion height threshold
    EXPECT_EQ(low.c.cls, analysis::MorphClass::undulation) << describe(low.m, low.c);
    EXPECT_TRUE(low.m.protrusions.empty()) << describe(low.m, low.c);
    const Shape broad = shape(shapes::ripple(1.8, 0.25));  // bumps above it, but lower than min_length
    EXPECT_EQ(broad.c.cls, analysis::MorphClass::undulation) << describe(broad.m, broad.c);
  }
}

// The rules themselves, on hand-made measures.
TEST(Classify, Rules) {
  auto pr = [](double length, double diameter, int tips = 1) {
    analysis::Protrusion p;
    p.length = length;
    p.diameter = diameter;
    p.aspect = length / diameter;
    p.tips = tips;
    return p;
  };
  analysis::Morphology m;
  analysis::ClassifyParams p;
  m.undulation = 0.5 * p.undulation_min;
  EXPECT_EQ(analysis::classify(m).cls, analysis::MorphClass::none);
  m.undulation = p.undulation_min;  // at the threshold: undulated
  EXPECT_EQ(analysis::classify(m).cls, analysis::MorphClass::undulation);
  m.protrusions = {pr(1.5, 4)};  // aspect 0.375 < bump_aspect: a low bump, still undulation
  EXPECT_EQ(analysis::classify(m).cls, analysis::MorphClass::undulation);
  EXPECT_EQ(analysis::classify(m).low_bumps, 1);
  m.protrusions = {pr(1.5, 4, 2)};  // also with two tips when lower than min_length
  EXPECT_EQ(analysis::classify(m).cls, analysis::MorphClass::undulation);
  m.protrusions = {pr(2.5, 6, 2)};  // a flat one >= min_length with two tips: branching
  EXPECT_EQ(analysis::classify(m).cls, analysis::MorphClass::protrusion);
  m.protrusions = {pr(2.5, 6)};  // ... with one tip: a low bump
  EXPECT_EQ(analysis::classify(m).cls, analysis::MorphClass::undulation);
  m.protrusions = {pr(p.min_length, 2 * p.min_length)};  // aspect 0.5 at min_length: rounded
  EXPECT_EQ(analysis::classify(m).cls, analysis::MorphClass::protrusion);
  m.protrusions = {pr(3, 4), pr(8, 4)};  // one rounded, one tube: tubes win a tie
  EXPECT_EQ(analysis::classify(m).cls, analysis::MorphClass::thin_tube);
  m.protrusions = {pr(3, 4), pr(3, 4), pr(8, 4)};  // rounded ones in the majority
  EXPECT_EQ(analysis::classify(m).cls, analysis::MorphClass::protrusion);
  m.protrusions = {pr(1.9, 1)};  // aspect 1.9 but lower than min_length: a low bump
  EXPECT_EQ(analysis::classify(m).cls, analysis::MorphClass::undulation);
  // thick from the median diameter, at the threshold included
  m.protrusions = {pr(8, p.thick_diameter), pr(9, p.thick_diameter - 1), pr(20, p.thick_diameter + 1)};
  const auto c = analysis::classify(m);
  EXPECT_EQ(c.cls, analysis::MorphClass::thick_tube);
  EXPECT_DOUBLE_EQ(c.tube_diameter, p.thick_diameter);
  analysis::ClassifyParams bad;
  bad.bump_aspect = 2 * bad.tube_aspect;
  EXPECT_THROW(analysis::classify(m, bad), InvalidInput);
  bad = {};
  bad.undulation_min = std::nan("");
  EXPECT_THROW(analysis::classify(m, bad), InvalidInput);
}

// The command: `analyze` prints the class, in CSV and in JSON with the rule that decided.
TEST(Classify, AnalyzeCommandPrintsTheClass) {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / ("tv_test_classify_" + std::to_string(::getpid()));
  fs::create_directories(d);
  const Tissue tubes = shapes::bumped_vesicle({{X, 7, 0.09}, {-X, 7, 0.09}, {Z, 7, 0.09}}, kCells);
  export_obj((d / "tubes.obj").string(), tubes.topo, tubes.X);
  export_obj((d / "sphere.obj").string(), shapes::base_vesicle(kCells).topo, shapes::base_vesicle(kCells).X);
  auto run = [&](const std::string& args) {
    const std::string out = (d / "out.txt").string();
    const std::string cmd = std::string(TV_BINARY) + " analyze " + args + " > " + out + " 2>&1";
    const int rc = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << cmd;
    std::stringstream s;
    s << std::ifstream(out).rdbuf();
    return s.str();
  };
  const std::string csv = run((d / "tubes.obj").string() + " " + (d / "sphere.obj").string());
  EXPECT_NE(csv.find(",class,outer_surface\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",thin_tube,closed\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",none,closed\n"), std::string::npos) << csv;
  // a smaller split makes the same tubes thick
  const std::string json = run("--json --thick-diameter 2 " + (d / "tubes.obj").string());
  EXPECT_NE(json.find("\"class\": \"thick_tube\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"class_reason\": \"3 tube(s)"), std::string::npos) << json;
  fs::remove_all(d);
}
