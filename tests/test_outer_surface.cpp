// analyze's precondition: a closed outer surface. A sheet (open monolayer) has none, labelled or
// not; a vesicle and an aggregate have one. `analyze` says so instead of measuring protrusions.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"
#include "src/analysis/analysis.h"
#include "src/analysis/morphology.h"

namespace fs = std::filesystem;
using namespace tv;

namespace {
analysis::OuterSurface closure_of(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  return analysis::outer_surface_closure(t.topo, g);
}
// The same tissue through an OBJ file: no face labels.
Tissue unlabelled(const Tissue& t, const fs::path& file) {
  export_obj(file.string(), t.topo, t.X);
  return Tissue::from_polys(import_tissue(file.string()), file.string());
}
}  // namespace

TEST(OuterSurface, SheetIsOpenVesicleAndAggregateAreClosed) {
  const fs::path d = fs::temp_directory_path() / ("tv_test_outer_" + std::to_string(::getpid()));
  fs::create_directories(d);
  const Tissue sheet = Tissue::from_polys(build_sheet(60, 1));
  const Tissue vesicle = Tissue::from_polys(build_vesicle(60, 1));
  const Tissue aggregate = Tissue::from_polys(build_aggregate(60, 1));
  // Built sheet: its apical faces form an open surface whose rim is its boundary.
  const auto s = closure_of(sheet);
  EXPECT_FALSE(s.closed);
  EXPECT_GT(s.boundary_edges, 0);
  EXPECT_NE(s.reason.find("sheet"), std::string::npos) << s.reason;
  // Without labels the whole surface of the sheet is closed, but it is both sides of a monolayer.
  const auto su = closure_of(unlabelled(sheet, d / "sheet.obj"));
  EXPECT_FALSE(su.closed);
  EXPECT_EQ(su.boundary_edges, 0);
  EXPECT_GT(su.two_sided, 0.5);
  for (const Tissue& t :
       {vesicle, aggregate, unlabelled(vesicle, d / "v.obj"), unlabelled(aggregate, d / "a.obj")}) {
    const auto c = closure_of(t);
    EXPECT_TRUE(c.closed) << c.reason;
    EXPECT_EQ(c.boundary_edges, 0);
    EXPECT_LT(c.two_sided, 0.5);
  }

  // A surface face of the vesicle relabelled Lateral (an I->H with a virtual cap did this before
  // the fix of docs/topology.md, "Face kinds at the surface"): an island inside the apical
  // surface, still part of it; the sheet's Lateral rim borders its basal faces and is no island.
  {
    Tissue v = vesicle;
    int f = 0;
    while (!(v.topo.is_surface_face(f) && v.topo.face_kind[f] == FaceKind::Apical)) ++f;
    v.topo.face_kind[f] = FaceKind::Lateral;
    const auto c = closure_of(v);
    EXPECT_TRUE(c.closed) << c.reason;
    EXPECT_EQ(c.faces, closure_of(vesicle).faces);
    Geometry g;
    compute_geometry(v.topo, v.X, g);
    const std::vector<int> outer = analysis::outer_surface_faces(v.topo, g);
    EXPECT_TRUE(std::binary_search(outer.begin(), outer.end(), f));
    int apical = 0;  // the sheet's outer surface: its apical faces only, not its Lateral rim
    for (int h = 0; h < sheet.topo.num_faces; ++h)
      apical += sheet.topo.is_surface_face(h) && sheet.topo.face_kind[h] == FaceKind::Apical;
    EXPECT_EQ(closure_of(sheet).faces, apical);
  }

  // The command: the sheet's morphology columns are empty and it says why; the vesicle's are not.
  const std::string out = (d / "out.csv").string(), err = (d / "err.txt").string();
  const std::string cmd = std::string(TV_BINARY) + " analyze " + (d / "sheet.obj").string() + " " +
                          (d / "v.obj").string() + " > " + out + " 2> " + err;
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0);
  std::ifstream f(out);
  std::string header, row_sheet, row_vesicle;
  std::getline(f, header), std::getline(f, row_sheet), std::getline(f, row_vesicle);
  EXPECT_EQ(header.substr(header.rfind(',') + 1), "outer_surface");
  EXPECT_NE(row_sheet.find(",,,,,,,,,open"), std::string::npos) << row_sheet;
  EXPECT_EQ(row_vesicle.substr(row_vesicle.rfind(',') + 1), "closed") << row_vesicle;
  std::stringstream e;
  e << std::ifstream(err).rdbuf();
  EXPECT_NE(e.str().find("sheet.obj: its outer surface is both sides of one monolayer"), std::string::npos)
      << e.str();
  fs::remove_all(d);
}
