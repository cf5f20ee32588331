// Import/export round trips and every bad-input case of the foundation issue, through the
// library and through the `turingvertex check` command (exit codes per INTERFACE.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"
#include "geometry/validity.h"
#include "src/checkpoint.h"
#include "src/load.h"

using namespace tv;
namespace fs = std::filesystem;

namespace {

fs::path tmpdir() {
  static fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("tv_test_io_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

std::string write(const std::string& name, const std::string& content) {
  const fs::path p = tmpdir() / name;
  std::ofstream(p) << content;
  return p.string();
}

struct CmdResult {
  int code;
  std::string out;
};
CmdResult run_cmd(const std::string& args) {
  const std::string outp = (tmpdir() / "cmd_out.txt").string();
  const std::string cmd = std::string(TV_BINARY) + " " + args + " > " + outp + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream f(outp);
  std::stringstream ss;
  ss << f.rdbuf();
  return {WEXITSTATUS(rc), ss.str()};
}

std::set<std::pair<long, long>> adjacency(const Tissue& t) {
  std::set<std::pair<long, long>> s;
  for (int f : t.topo.interior_faces) {
    long a = t.topo.face_cell0[f], b = t.topo.face_cell1[f];
    s.emplace(std::min(a, b), std::max(a, b));
  }
  return s;
}

// A unit cube as OBJ text, with optional face omitted or extra lines.
std::string cube_obj(bool drop_last_face = false, const std::string& first_vertex = "0 0 0") {
  std::string s = "o c0\nv " + first_vertex +
                  "\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                  "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\n";
  if (!drop_last_face) s += "f 4 1 5 8\n";
  return s;
}

}  // namespace

TEST(IO, ObjRoundTripBlock) {
  PolyTissue p = build_block(3, 2, 2);
  for (std::size_t v = 0; v < p.points.size(); ++v)
    p.points[v] += 0.05 * Vec3(std::sin(1.3 * v), std::cos(0.7 * v), std::sin(2.1 * v));
  Tissue a = Tissue::from_polys(p);
  const std::string path = (tmpdir() / "block.obj").string();
  export_obj(path, a.topo, a.X, &a.state.id);
  Tissue b = Tissue::from_polys(import_tissue(path), path);
  EXPECT_EQ(b.topo.num_cells, a.topo.num_cells);
  EXPECT_EQ(b.topo.num_faces, a.topo.num_faces);
  EXPECT_EQ(b.topo.num_edges(), a.topo.num_edges());
  EXPECT_EQ(b.X.cols(), a.X.cols());
  EXPECT_EQ(adjacency(b), adjacency(a));
  Geometry ga, gb;
  compute_geometry(a.topo, a.X, ga);
  compute_geometry(b.topo, b.X, gb);
  // assimp reads 32-bit floats: coordinates O(3) carry ~3 * 2^-24 error, volumes O(1) a few 1e-7
  EXPECT_LT((ga.cell_volume - gb.cell_volume).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_TRUE(check_tissue(b).valid);
}

TEST(IO, ImportOrientsInwardCellOutward) {
  // the cube with every face wound inward must come back with positive volume
  std::string s = "o c0\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                  "f 2 3 4 1\nf 8 7 6 5\nf 5 6 2 1\nf 6 7 3 2\nf 7 8 4 3\nf 8 5 1 4\n";
  Tissue t = Tissue::from_polys(import_tissue(write("inward.obj", s)));
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  EXPECT_NEAR(g.cell_volume[0], 1.0, 1e-6);
}

TEST(IO, VtuIsWellFormed) {
  Tissue a = Tissue::from_polys(build_block(2, 1, 1));
  const std::string path = (tmpdir() / "t.vtu").string();
  export_vtu(path, a.topo, a.X, {{"volume", {1.0, 1.0}}});
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string s = ss.str();
  EXPECT_NE(s.find("NumberOfCells=\"2\""), std::string::npos);
  EXPECT_NE(s.find("Name=\"faceoffsets\""), std::string::npos);
  EXPECT_NE(s.find("42 42"), std::string::npos);
  EXPECT_NE(s.find("</VTKFile>"), std::string::npos);
}

TEST(IO, CheckpointRoundTripIsExact) {
  PolyTissue p = build_block(2, 2, 1);
  for (std::size_t v = 0; v < p.points.size(); ++v) p.points[v] += 1e-3 * Vec3(std::sin(v * 1.0), 0.1 * v, 0);
  Tissue a = Tissue::from_polys(p);
  a.state.species = {"A", "I"};
  a.state.init(a.topo.num_cells);
  a.state.m.setRandom();
  a.state.v_eq[1] = 1.0 / 3.0;
  RunClock clk;
  clk.t = 0.1 + 0.2;  // not representable in decimal: must round-trip exactly
  clk.step = 42;
  const std::string path = (tmpdir() / "cp.tvc").string();
  write_checkpoint(path, a, clk, "[run]\nt_end = 1\n");
  ASSERT_TRUE(is_checkpoint(path));
  Checkpoint cp = read_checkpoint(path);
  EXPECT_EQ(cp.clock.t, clk.t);
  EXPECT_EQ(cp.clock.step, 42);
  EXPECT_EQ(cp.scene, "[run]\nt_end = 1\n");
  EXPECT_TRUE((cp.tissue.X.array() == a.X.array()).all());
  EXPECT_TRUE((cp.tissue.state.m.array() == a.state.m.array()).all());
  EXPECT_EQ(cp.tissue.state.v_eq, a.state.v_eq);
  EXPECT_EQ(cp.tissue.topo.face_vtx, a.topo.face_vtx);
}

TEST(IO, TruncatedCheckpointIsReadError) {
  Tissue a = Tissue::from_polys(build_block(2, 1, 1));
  const std::string path = (tmpdir() / "cp2.tvc").string();
  write_checkpoint(path, a, RunClock{}, "");
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string half = ss.str().substr(0, ss.str().size() / 2);
  const std::string bad = write("cp_trunc.tvc", half);
  EXPECT_THROW(read_checkpoint(bad), ReadError);
  auto r = run_cmd("check " + bad);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("cp_trunc.tvc"), std::string::npos) << r.out;
}

// ---- bad input, each with one clear message naming the file and exit code 1 or 2 ----

TEST(BadInput, EmptyFile) {
  const std::string p = write("empty.obj", "");
  EXPECT_THROW(import_tissue(p), ReadError);
  auto r = run_cmd("check " + p);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("empty.obj: the file is empty"), std::string::npos) << r.out;
}

TEST(BadInput, MissingFile) {
  auto r = run_cmd("check /nonexistent/nothing.obj");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("no such file"), std::string::npos) << r.out;
}

TEST(BadInput, NotAMesh) {
  const std::string p = write("notmesh.obj", "\x01\x02 this is not a mesh at all {}[]\n\x7f\x7f\n");
  auto r = run_cmd("check " + p);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("notmesh.obj"), std::string::npos) << r.out;
}

TEST(BadInput, NaNCoordinate) {
  const std::string p = write("nan.obj", cube_obj(false, "nan 0 0"));
  auto r = run_cmd("check " + p);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("non-finite"), std::string::npos) << r.out;
  const std::string q = write("inf.obj", cube_obj(false, "inf 0 0"));
  r = run_cmd("check " + q);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("non-finite"), std::string::npos) << r.out;
}

TEST(BadInput, OpenCell) {
  const std::string p = write("open.obj", cube_obj(true));
  try {
    import_tissue(p);
    FAIL() << "open cell accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("cell 0 is not closed"), std::string::npos) << e.what();
  }
  auto r = run_cmd("check --json " + p);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("\"valid\":false"), std::string::npos) << r.out;
}

TEST(BadInput, NonManifoldEdge) {
  // one "cell" made of two tetrahedra sharing only the edge 1-2: that edge has 4 faces
  const std::string s =
      "o bowtie\nv 0 0 0\nv 0 0 1\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\n"
      "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
      "f 1 5 2\nf 1 2 6\nf 1 6 5\nf 2 5 6\n";
  const std::string p = write("nonmanifold.obj", s);
  auto r = run_cmd("check " + p);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("non-manifold edge"), std::string::npos) << r.out;
}

TEST(BadInput, FaceClaimedByThreeCells) {
  // cube A [0,1]^3, cube B [1,2]x[0,1]^2 share the face x = 1; pyramid C claims it as well
  std::string s = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                  "v 2 0 0\nv 2 1 0\nv 2 0 1\nv 2 1 1\nv 1.5 0.5 0.5\n";
  s += "o A\nf 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
  s += "o B\nf 2 3 10 9\nf 6 11 12 7\nf 2 9 11 6\nf 9 10 12 11\nf 10 3 7 12\nf 2 6 7 3\n";
  s += "o C\nf 2 3 7 6\nf 2 13 3\nf 3 13 7\nf 7 13 6\nf 6 13 2\n";
  const std::string p = write("three.obj", s);
  auto r = run_cmd("check " + p);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("claimed by three or more cells"), std::string::npos) << r.out;
}

TEST(BadInput, DuplicateFace) {
  const std::string p = write("dup.obj", cube_obj() + "f 1 4 3 2\n");
  auto r = run_cmd("check " + p);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("duplicate face"), std::string::npos) << r.out;
}

TEST(BadInput, InvertedCell) {
  // vertex (1,1,1) pushed through the bottom: the cell folds over itself
  std::string s = cube_obj();
  s.replace(s.find("v 1 1 1"), 7, "v 0.9 0.9 -2");
  const std::string p = write("inverted.obj", s);
  auto r = run_cmd("check " + p);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("invert"), std::string::npos) << r.out;
}

TEST(BadInput, ZeroCells) {
  const std::string p = write("nocells.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  auto r = run_cmd("check " + p);
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("nocells.obj"), std::string::npos) << r.out;
}

TEST(Check, ValidBlockJson) {
  Tissue a = Tissue::from_polys(build_block(2, 2, 1));
  const std::string path = (tmpdir() / "ok.obj").string();
  export_obj(path, a.topo, a.X);
  auto r = run_cmd("check --json " + path);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"cells\":4,"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"valid\":true"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"volume_mean\":1"), std::string::npos) << r.out;
}
