// Import/export round trips and every bad-input case of the foundation issue, through the
// library and through the `turingvertex check` command (exit codes per docs/interface.md).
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
  export_vtu(path, a.topo, a.X, {{"volume", {1.0, 1.0}}}, {true});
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
  a.state.m = a.state.m.cwiseAbs();  // amounts are >= 0 (checkpoints with negative ones are refused)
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
  // every key once (volume_min and volume_mean were written twice)
  for (const char* key : {"\"volume_min\":", "\"volume_mean\":", "\"volume_max\":", "\"cells\":"}) {
    const auto first = r.out.find(key);
    ASSERT_NE(first, std::string::npos) << key;
    EXPECT_EQ(r.out.find(key, first + 1), std::string::npos) << key << " twice in " << r.out;
  }
}

// ---- the direct OBJ reader: the project's convention and common variants ----

namespace {
void expect_same_tissue(const Tissue& a, const Tissue& b, const std::string& what);
}  // namespace

TEST(ObjReader, VariantsOfOneCube) {
  // CRLF, comments, v/vt/vn index forms, negative indices, a line continuation, a material
  // change inside the cell (assimp would split it into two meshes), vt/vn/s lines ignored.
  const std::string s =
      "# a cube\r\nmtllib x.mtl\r\no cube\r\nv 0 0 0\r\nv 1 0 0\r\nv 1 1 0 # trailing comment\r\nv 0 1 0\r\n"
      "v 0 0 1\r\nv 1 0 1\r\nv 1 1 1\r\nv 0 1 1 1.0\r\nvt 0 0\r\nvn 0 0 1\r\ns off\r\nusemtl red\r\n"
      "f 1/1 4/1 3/1 2/1\r\nf 5//1 6//1 7//1 8//1\r\nusemtl blue\r\nf 1/1/1 2/1/1 6/1/1 5/1/1\r\n"
      "f -7 -6 \\\r\n -2 -3\r\nf 3 4 8 7\r\nf 4 1 5 8\r\n";
  ImportInfo info;
  Tissue t = Tissue::from_polys(import_tissue(write("variants.obj", s), {}, &info));
  EXPECT_EQ(info.reader, "obj");
  EXPECT_EQ(t.topo.num_cells, 1);
  EXPECT_EQ(t.topo.num_faces, 6);
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  EXPECT_NEAR(g.cell_volume[0], 1.0, 1e-12);  // doubles end to end
}

TEST(ObjReader, GroupsAreCellsWhenNoObjects) {
  // two unit cubes as `g` groups sharing the face x = 1, the second group split in two places
  std::string s = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                  "v 2 0 0\nv 2 1 0\nv 2 0 1\nv 2 1 1\n";
  s += "g A\nf 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
  s += "g B\nf 2 3 10 9\nf 6 11 12 7\nf 2 9 11 6\ng A\ng B\nf 9 10 12 11\nf 10 3 7 12\nf 2 6 7 3\n";
  Tissue t = Tissue::from_polys(import_tissue(write("groups.obj", s)));
  EXPECT_EQ(t.topo.num_cells, 2);
  EXPECT_EQ(t.topo.interior_faces.size(), 1u);
}

TEST(ObjReader, ErrorsNameFileAndLine) {
  auto message = [](const std::string& name, const std::string& text) {
    try {
      import_tissue(write(name, text));
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("badv.obj", "o c\nv 0 0 0\nv 1 zero 0\n").find("badv.obj:3: vertex needs three numbers"),
            std::string::npos);
  EXPECT_NE(message("badf.obj", "o c\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").find("badf.obj:5: face uses vertex 9"),
            std::string::npos);
  EXPECT_NE(message("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n").find("zero.obj:4: face uses vertex index 0"),
            std::string::npos);
  EXPECT_NE(message("neg.obj", "v 0 0 0\nf -1 -2 -3\n").find("neg.obj:2:"), std::string::npos);
  EXPECT_THROW(import_tissue(write("badv2.obj", "v 1 2\n")), ReadError);
  EXPECT_THROW(import_tissue(write("badf2.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n")), ReadError);
}

TEST(ObjReader, AgreesWithAssimp) {
  const Tissue a = Tissue::from_polys(build_sheet(30, 2));
  const std::string path = (tmpdir() / "sheet30.obj").string();
  export_obj(path, a.topo, a.X, &a.state.id);
  ImportOptions via_assimp;
  via_assimp.obj_through_assimp = true;
  const Tissue d = Tissue::from_polys(import_tissue(path), path);
  const Tissue s = Tissue::from_polys(import_tissue(path, via_assimp), path);
  expect_same_tissue(d, s, "direct vs assimp");
  // the direct reader keeps the 17 digits export_obj writes: the same tissue, bit for bit
  EXPECT_TRUE((d.X.array() == a.X.array()).all());
  EXPECT_EQ(d.topo.face_vtx, a.topo.face_vtx);
  EXPECT_EQ(d.topo.cell_face, a.topo.cell_face);
}

// ---- files from assimp's own exporters: triangle-only formats are recovered or refused ----

namespace {

struct Shape {
  std::vector<std::multiset<int>> polygon_sizes;  // per cell
  std::size_t shared = 0;
  Eigen::VectorXd volume;
  Eigen::Matrix3Xd centroid;
};

Shape shape_of(const Tissue& t) {
  Shape s;
  for (int j = 0; j < t.topo.num_cells; ++j) {
    std::multiset<int> m;
    for (int p = t.topo.cell_ptr[j]; p < t.topo.cell_ptr[j + 1]; ++p) {
      const int f = t.topo.cell_face[p];
      m.insert(t.topo.face_ptr[f + 1] - t.topo.face_ptr[f]);
    }
    s.polygon_sizes.push_back(m);
  }
  s.shared = t.topo.interior_faces.size();
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  s.volume = g.cell_volume;
  s.centroid = g.cell_centroid;
  return s;
}

// Same cells (matched by nearest centroid: a format may reorder its nodes), the same polygons
// per cell, the same number of shared faces and the same volumes.
void expect_same_tissue(const Tissue& a, const Tissue& b, const std::string& what) {
  const Shape x = shape_of(a), y = shape_of(b);
  ASSERT_EQ(y.polygon_sizes.size(), x.polygon_sizes.size()) << what;
  EXPECT_EQ(y.shared, x.shared) << what;
  double worst = 0;
  std::set<Eigen::Index> used;
  for (Eigen::Index j = 0; j < x.centroid.cols(); ++j) {
    Eigen::Index k = 0;
    (y.centroid.colwise() - x.centroid.col(j)).colwise().norm().minCoeff(&k);
    used.insert(k);
    EXPECT_EQ(y.polygon_sizes[k], x.polygon_sizes[j]) << what << " cell " << j;
    worst = std::max(worst, std::abs(x.volume[j] - y.volume[k]));
  }
  EXPECT_EQ(used.size(), x.polygon_sizes.size()) << what << ": cells do not match one to one";
  // 32-bit float coordinates O(3): relative error a few 2^-24 per coordinate, so cell volumes
  // O(1) agree to ~1e-6; 1e-5 leaves margin
  EXPECT_LT(worst, 1e-5) << what;
}

}  // namespace

class TriangleFormats : public ::testing::TestWithParam<std::pair<const char*, const char*>> {};

TEST_P(TriangleFormats, RecoveredFromAssimpExport) {
  const auto [format, ext] = GetParam();
  for (const auto& [name, poly] : std::vector<std::pair<std::string, PolyTissue>>{
           {"block", build_block(3, 2, 1)}, {"sheet", build_sheet(20, 1)}, {"vesicle", build_vesicle(60, 1)}}) {
    const Tissue a = Tissue::from_polys(poly);
    const std::string path = (tmpdir() / (name + "_tri." + ext)).string();
    export_assimp(path, format, a.topo, a.X, /*triangulate=*/true, &a.state.id);
    ImportInfo info;
    const Tissue b = Tissue::from_polys(import_tissue(path, {}, &info), path);
    EXPECT_GT(info.triangles_merged, 0) << name << " " << format;
    expect_same_tissue(a, b, name + " via " + format);
    EXPECT_TRUE(check_tissue(b).valid) << name << " " << format;
  }
}

INSTANTIATE_TEST_SUITE_P(IO, TriangleFormats,
                         ::testing::Values(std::pair{"glb2", "glb"}, std::pair{"gltf2", "gltf"},
                                           std::pair{"obj", "obj"}, std::pair{"3mf", "3mf"}),
                         [](const auto& param_info) { return std::string(param_info.param.first); });

TEST(TriangleFormats, TwoMaterialsInOneCell) {
  const Tissue a = Tissue::from_polys(build_block(2, 2, 1));
  for (const auto& [format, ext] : {std::pair{"glb2", "glb"}, std::pair{"obj", "obj"}}) {
    const std::string path = (tmpdir() / (std::string("twomat.") + ext)).string();
    export_assimp(path, format, a.topo, a.X, false, nullptr, /*two_materials_cell=*/1);
    const Tissue b = Tissue::from_polys(import_tissue(path), path);
    expect_same_tissue(a, b, std::string("two materials via ") + format);
  }
}

TEST(TriangleFormats, OneMeshFilesAreRefusedWithTheConvention) {
  const Tissue a = Tissue::from_polys(build_block(2, 1, 1));
  // assimp's STL (ASCII and binary) and PLY writers put the whole scene in one solid / mesh
  for (const auto& [format, ext] : {std::pair{"stl", "stl"}, std::pair{"stlb", "stl"}, std::pair{"ply", "ply"},
                                    std::pair{"plyb", "ply"}}) {
    const std::string path = (tmpdir() / (std::string("onemesh_") + format + "." + ext)).string();
    export_assimp(path, format, a.topo, a.X, false);
    try {
      const Tissue b = Tissue::from_polys(import_tissue(path), path);
      FAIL() << format << " accepted with " << b.topo.num_cells << " cells";
    } catch (const InvalidInput& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("one mesh or node per cell"), std::string::npos) << format << ": " << m;
      EXPECT_NE(m.find(path), std::string::npos) << m;
    }
  }
  // an OBJ without any o/g line: one cell, the same advice
  std::string s = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                  "v 2 0 0\nv 2 1 0\nv 2 0 1\nv 2 1 1\n"
                  "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n"
                  "f 2 3 10 9\nf 6 11 12 7\nf 2 9 11 6\nf 9 10 12 11\nf 10 3 7 12\nf 2 6 7 3\n";
  try {
    import_tissue(write("ungrouped.obj", s));
    FAIL() << "ungrouped OBJ accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("one object (o) or group (g) per cell"), std::string::npos) << e.what();
  }
}

TEST(TriangleFormats, MultiSolidStlWithDifferentDiagonals) {
  // Two unit cubes sharing the face x = 1, one ASCII STL solid each (hand-written here as CAD
  // tools write multi-body STL); the two cells split the shared square along different diagonals.
  std::ostringstream s;
  for (int k = 0; k < 2; ++k) {
    const double x0 = k;
    const double v[8][3] = {{x0, 0, 0}, {x0 + 1, 0, 0}, {x0 + 1, 1, 0}, {x0, 1, 0},
                            {x0, 0, 1}, {x0 + 1, 0, 1}, {x0 + 1, 1, 1}, {x0, 1, 1}};
    const int q[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
    s << "solid cell_" << k << "\n";
    for (const auto& f : q)
      for (int h = 0; h < 2; ++h) {
        const int a = k == 0 ? f[0] : f[1], b = k == 0 ? f[1 + h] : f[2 + h], c = k == 0 ? f[2 + h] : f[(3 + h) % 4];
        s << " facet normal 0 0 0\n  outer loop\n";
        for (int i : {a, b, c}) s << "   vertex " << v[i][0] << " " << v[i][1] << " " << v[i][2] << "\n";
        s << "  endloop\n endfacet\n";
      }
    s << "endsolid cell_" << k << "\n";
  }
  ImportInfo info;
  const Tissue t = Tissue::from_polys(import_tissue(write("two_solids.stl", s.str()), {}, &info));
  EXPECT_EQ(info.triangles_read, 24);
  EXPECT_EQ(info.triangles_merged, 24);
  EXPECT_EQ(t.topo.num_cells, 2);
  EXPECT_EQ(t.topo.num_faces, 11);
  EXPECT_EQ(t.topo.interior_faces.size(), 1u);
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  EXPECT_NEAR(g.cell_volume[0], 1.0, 1e-6);
  EXPECT_NEAR(g.cell_volume[1], 1.0, 1e-6);
}

TEST(TriangleFormats, UnmergedTrianglesAreNeverValid) {
  // merging off: the cells lose their shared faces, and `check` must say so
  const Tissue a = Tissue::from_polys(build_block(2, 2, 1));
  const std::string path = (tmpdir() / "tri_block.glb").string();
  export_assimp(path, "glb2", a.topo, a.X, true);
  ImportOptions off;
  off.merge_triangles = false;
  const Tissue b = Tissue::from_polys(import_tissue(path, off), path);
  EXPECT_EQ(b.topo.interior_faces.size(), 0u);
  EXPECT_FALSE(joined_check(b, path).first.empty());
  auto r = run_cmd("check " + path);
  EXPECT_EQ(r.code, 0) << r.out;  // recovered by default
  EXPECT_NE(r.out.find("(4 shared)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("triangles merged back"), std::string::npos) << r.out;
  // two cubes side by side that do not share their face (each lists its own copy): not joined
  std::string s = cube_obj();
  s += "o c1\nv 2 0 0\nv 3 0 0\nv 3 1 0\nv 2 1 0\nv 2 0 1\nv 3 0 1\nv 3 1 1\nv 2 1 1\n"
       "f 9 12 11 10\nf 13 14 15 16\nf 9 10 14 13\nf 10 11 15 14\nf 11 12 16 15\nf 12 9 13 16\n";
  r = run_cmd("check " + write("apart.obj", s));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("not joined"), std::string::npos) << r.out;
}

// ---- scale and units ----

TEST(Check, WarnsOnVolumeScaleAndScaleFixesIt) {
  PolyTissue p = build_block(2, 2, 1);
  for (auto& x : p.points) x *= 10;  // a tissue in micrometres: cell volume 1000
  const Tissue a = Tissue::from_polys(p);
  const std::string path = (tmpdir() / "um.obj").string();
  export_obj(path, a.topo, a.X);
  auto r = run_cmd("check " + path);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("warning:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("scale the tissue by 0.1"), std::string::npos) << r.out;  // (1 / 1000)^(1/3)
  r = run_cmd("check --scale 0.1 " + path);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.find("warning:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" mean 1 "), std::string::npos) << r.out;
  r = run_cmd("check --scale -1 " + path);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_EQ(volume_scale_warning(9.9, 1, "x"), "");
  EXPECT_EQ(volume_scale_warning(0.11, 1, "x"), "");
  EXPECT_NE(volume_scale_warning(0.09, 1, "x"), "");
}
