// VTK files both ways: fixtures written by ParaView 5.11 and meshio 5.0 (tests/data/vtk/, made by
// tests/data/vtk/make_fixtures.py) read back as the tissue they came from; our binary and ASCII
// VTU read back exactly; broken files refused with the file and the problem named.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"
#include "src/load.h"
#include "src/vtu_read.h"
#include "tests/test_files.h"

namespace fs = std::filesystem;
using namespace tv;

namespace {

const fs::path kData = fs::path(TV_SOURCE_DIR) / "tests/data/vtk";

using tv::test::slurp;

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("tv_vtk_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string write(const fs::path& d, const std::string& name, const std::string& text) {
  std::ofstream((d / name).string(), std::ios::binary) << text;
  return (d / name).string();
}

const std::vector<double>* field(const VtuTissue& v, const std::string& name) {
  for (const auto& [n, vals] : v.fields)
    if (n == name) return &vals;
  return nullptr;
}

template <class E, class F>
std::string refusal(F f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "no exception of the expected type";
  return {};
}

struct Built {
  Tissue t;
  Geometry g;
};
Built build(const VtuTissue& v, const std::string& path) {
  Built b{Tissue::from_polys(v.polys, path), {}};
  compute_geometry(b.t.topo, b.t.X, b.g);
  return b;
}

// Which tool wrote each fixture, and the tolerance its number format allows. Binary files keep
// the Float64 bits, and ParaView's XML ASCII and ours write 17 significant digits: the same
// positions, volumes equal to rounding (1e-12 relative). ParaView's legacy ASCII writes 11
// significant digits and meshio's ASCII 12 ("%.11e"): positions within 5e-12 |x| (|x| < 2 here),
// so a cell of volume ~1 and area ~6 moves by ~1e-10; 1e-9 leaves a factor 10.
struct Fixture {
  const char* file;
  double tol;  // relative, on volumes and the `volume` array
};
const Fixture kFixtures[] = {
    {"run_binary.vtu", 1e-12},                   // turingvertex run, output.vtu_format = "binary"
    {"run_ascii.vtu", 1e-12},                    // turingvertex run, output.vtu_format = "ascii"
    {"paraview_default.vtu", 1e-12},             // ParaView 5.11 SaveData: appended raw, uncompressed, UInt64
    {"paraview_zlib.vtu", 1e-12},                // appended raw, zlib
    {"paraview_zlib_base64.vtu", 1e-12},         // appended base64, zlib
    {"paraview_binary_zlib_uint32.vtu", 1e-12},  // inline base64, zlib, UInt32 headers (its VTK 9.2)
    {"paraview_binary_uint32.vtu", 1e-12},       // inline base64, uncompressed, UInt32 headers
    {"paraview_ascii.vtu", 1e-12},               // ASCII with <InformationKey> blocks
    {"paraview_legacy_ascii.vtk", 1e-9},         // legacy 5.1 ASCII, METADATA blocks, 11 digits
    {"paraview_legacy_binary.vtk", 1e-12},       // legacy 5.1 binary (big-endian)
    {"meshio_binary.vtu", 1e-12},                // meshio 5.0 write(binary=True): zlib, inline base64
    {"meshio_ascii.vtu", 1e-9},                  // meshio 5.0 write(binary=False): 12 digits
};

}  // namespace

TEST(VtkFormats, FixturesFromParaViewAndMeshioAreTheSourceTissue) {
  const std::string src = (kData / "source.vtu").string();
  const VtuTissue s = read_vtk_any(src);
  const Built S = build(s, src);
  ASSERT_EQ(S.t.num_cells(), 6);
  const auto* sid = field(s, "id");
  ASSERT_NE(sid, nullptr);
  for (const Fixture& fx : kFixtures) {
    SCOPED_TRACE(fx.file);
    const std::string path = (kData / fx.file).string();
    const VtuTissue v = read_vtk_any(path);
    const Built B = build(v, path);
    ASSERT_EQ(B.t.num_cells(), S.t.num_cells());
    EXPECT_EQ(B.t.topo.num_faces, S.t.topo.num_faces);
    EXPECT_EQ(B.t.topo.interior_faces.size(), S.t.topo.interior_faces.size());
    EXPECT_EQ(B.t.X.cols(), S.t.X.cols());
    // the tools keep the cell order (ours is sorted by vertex count, which meshio needs)
    for (int j = 0; j < S.t.num_cells(); ++j) {
      EXPECT_EQ(B.t.topo.cell_face_count(j), S.t.topo.cell_face_count(j)) << "cell " << j;
      EXPECT_NEAR(B.g.cell_volume[j], S.g.cell_volume[j], fx.tol * S.g.cell_volume[j]) << "cell " << j;
    }
    const auto* id = field(v, "id");
    ASSERT_NE(id, nullptr) << "the cell data lost 'id'";
    // a run from a mesh numbers its cells afresh (0..5 in file order); the tools keep source's ids
    if (std::string(fx.file).rfind("run_", 0) == 0)
      for (int j = 0; j < S.t.num_cells(); ++j) EXPECT_EQ((*id)[j], j);
    else
      EXPECT_EQ(*id, *sid);
    const auto* vol = field(v, "volume");
    ASSERT_NE(vol, nullptr);
    for (int j = 0; j < S.t.num_cells(); ++j)
      EXPECT_NEAR((*vol)[j], S.g.cell_volume[j], fx.tol * S.g.cell_volume[j]);
  }
  // every VTK file in the folder is in the list above (a new fixture gets its row)
  int files = 0;
  for (const auto& e : fs::directory_iterator(kData)) {
    const std::string n = e.path().filename().string();
    if (!is_vtk_path(n) || n == "source.vtu") continue;
    ++files;
    EXPECT_TRUE(std::any_of(std::begin(kFixtures), std::end(kFixtures),
                            [&](const Fixture& f) { return n == f.file; }))
        << n << " is not tested";
  }
  EXPECT_EQ(files, static_cast<int>(std::size(kFixtures)));
}

TEST(VtkFormats, RunOutputCarriesParentBirthAndNeighbours) {
  for (const char* f : {"run_binary.vtu", "run_ascii.vtu"}) {
    SCOPED_TRACE(f);
    const std::string path = (kData / f).string();
    const VtuTissue v = read_vtk_any(path);
    const Built B = build(v, path);
    ASSERT_NE(field(v, "parent"), nullptr);
    ASSERT_NE(field(v, "birth_t"), nullptr);
    const auto* nc = field(v, "neighbour_count");
    ASSERT_NE(nc, nullptr);
    for (int j = 0; j < B.t.num_cells(); ++j) {
      EXPECT_EQ((*field(v, "parent"))[j], -1);  // initial cells
      EXPECT_EQ((*field(v, "birth_t"))[j], 0);
    }
    std::vector<int> count(B.t.num_cells(), 0);
    for (int fi : B.t.topo.interior_faces) ++count[B.t.topo.face_cell0[fi]], ++count[B.t.topo.face_cell1[fi]];
    for (int j = 0; j < B.t.num_cells(); ++j) EXPECT_EQ((*nc)[j], count[j]) << "cell " << j;
  }
  // the binary file is the compressed one
  EXPECT_NE(slurp(kData / "run_binary.vtu").find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);
  EXPECT_EQ(slurp(kData / "run_ascii.vtu").find("AppendedData"), std::string::npos);
}

TEST(VtkFormats, OursRoundTripsExactlyInBothEncodings) {
  Tissue t = Tissue::from_polys(build_vesicle(40, 2));
  t.state.parent.assign(t.num_cells(), 7);
  for (int j = 0; j < t.num_cells(); ++j) t.state.birth_t[j] = 0.1 * j + 1.0 / 3.0;
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  std::vector<double> vol(g.cell_volume.data(), g.cell_volume.data() + t.num_cells());
  std::vector<double> id(t.state.id.begin(), t.state.id.end());
  const fs::path d = temp_dir();
  std::size_t sizes[2];
  for (bool ascii : {false, true}) {
    SCOPED_TRACE(ascii ? "ascii" : "binary");
    const std::string path = (d / (ascii ? "a.vtu" : "b.vtu")).string();
    export_vtu(path, t.topo, t.X, {{"id", id}, {"volume", vol}},
               {ascii, &t.state.id, &t.state.parent, &t.state.birth_t});
    sizes[ascii] = fs::file_size(path);
    const VtuTissue v = read_vtu(path);
    ASSERT_EQ(v.polys.points.size(), static_cast<std::size_t>(t.X.cols()));
    for (int p = 0; p < t.X.cols(); ++p)
      EXPECT_EQ(v.polys.points[p], Vec3(t.X.col(p))) << "point " << p;  // exact
    const Built B = build(v, path);
    ASSERT_EQ(B.t.num_cells(), t.num_cells());
    EXPECT_EQ(B.t.topo.interior_faces.size(), t.topo.interior_faces.size());
    // cells come sorted by vertex count; `id` says which is which
    const auto& rid = *field(v, "id");
    for (int k = 0; k < t.num_cells(); ++k) {
      const int j = static_cast<int>(rid[k]);
      EXPECT_NEAR(B.g.cell_volume[k], g.cell_volume[j],
                  1e-12 * g.cell_volume[j]);  // same points; sums may reorder
      EXPECT_EQ((*field(v, "volume"))[k], vol[j]);
      EXPECT_EQ((*field(v, "birth_t"))[k], t.state.birth_t[j]);
      EXPECT_EQ((*field(v, "parent"))[k], 7);
      if (k > 0) {
        EXPECT_LE(B.t.topo.cellv_ptr[k] - B.t.topo.cellv_ptr[k - 1],
                  B.t.topo.cellv_ptr[k + 1] - B.t.topo.cellv_ptr[k]);
      }
    }
    const std::string doc = slurp(path);
    EXPECT_NE(doc.find("Name=\"volume_convention\""), std::string::npos);
    EXPECT_NE(doc.find("Name=\"neighbours\" NumberOfComponents=\""), std::string::npos);
  }
  EXPECT_LT(sizes[0] * 2, sizes[1]) << "binary " << sizes[0] << " B, ascii " << sizes[1] << " B";
  fs::remove_all(d);
}

TEST(VtkFormats, BrokenFilesNameTheFileAndTheProblem) {
  const fs::path d = temp_dir();
  const std::string def = slurp(kData / "paraview_default.vtu"), zl = slurp(kData / "paraview_zlib.vtu");
  auto msg_of = [&](const std::string& name, const std::string& text) {
    const std::string p = write(d, name, text);
    const std::string m = refusal<ReadError>([&] { read_vtk_any(p); });
    EXPECT_NE(m.find(p), std::string::npos) << m;
    return m;
  };
  auto has = [](const std::string& m, const char* what) {
    EXPECT_NE(m.find(what), std::string::npos) << m << "\n  should say: " << what;
  };
  // another compressor
  std::string lz4 = zl;
  lz4.replace(lz4.find("vtkZLibDataCompressor"), 21, "vtkLZ4DataCompressor");
  has(msg_of("lz4.vtu", lz4), "compressor 'vtkLZ4DataCompressor' cannot be read");
  // cut inside the appended data
  has(msg_of("cut.vtu", def.substr(0, def.size() - 200)), "ends before");
  // the deflate stream of an array overwritten (its header left alone)
  std::string bad = zl;
  const std::size_t start = bad.find('_', bad.find("<AppendedData")) + 1;
  const auto off = [&](const char* name) {
    const auto a = bad.find(std::string("Name=\"") + name + "\"");
    return static_cast<std::size_t>(std::stoul(bad.substr(bad.find("offset=\"", a) + 8)));
  };
  // the first block's data starts after 4 header words (UInt64): count, size, last size, its size
  for (std::size_t k = start + off("volume") + 32 + 2; k < start + off("volume") + 32 + 12; ++k)
    bad[k] ^= 0x5a;
  has(msg_of("zlib.vtu", bad), "array 'volume': zlib block 0 is corrupt");
  // base64 with a bad character (VTK puts the base64 text first, then the <InformationKey> blocks)
  std::string b64 = slurp(kData / "paraview_binary_uint32.vtu");
  const auto pa = b64.find("Name=\"Points\"");
  const auto text = b64.find_first_not_of(" \n", b64.find('>', pa) + 1);
  b64[text + 3] = '*';
  has(msg_of("b64.vtu", b64), "array 'Points': '*' is not a base64 character");
  // legacy: a cell that is not a polyhedron, a truncated binary file, an unknown section
  std::string leg = slurp(kData / "paraview_legacy_ascii.vtk");
  const auto ct = leg.find("CELL_TYPES");
  const auto first = leg.find("42", ct);
  leg.replace(first, 2, "12");
  has(msg_of("hex.vtk", leg), "has VTK type 12");
  const std::string lb = slurp(kData / "paraview_legacy_binary.vtk");
  has(msg_of("cutlegacy.vtk", lb.substr(0, lb.find("CELL_TYPES") - 10)), "ends inside its 158 binary values");
  has(msg_of("junk.vtk", "junk"), "not a VTK file (no '# vtk DataFile' first line");
  has(msg_of("poly.vtk", "# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\n"),
      "is not UNSTRUCTURED_GRID");
  has(msg_of(
          "garbage.vtk",
          "# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 float\n0 0 0\nWHAT 1\n"),
      ":7: unexpected keyword 'WHAT'");
  fs::remove_all(d);
}

TEST(VtkFormats, EveryCommandTakesParaViewFiles) {
  // check (load_any), and a run from tissue.kind = mesh (import_any) on ParaView's legacy binary
  const std::string bin = TV_BINARY;
  const fs::path d = temp_dir();
  for (const char* f : {"paraview_default.vtu", "paraview_legacy_binary.vtk"}) {
    const std::string cmd =
        bin + " check " + (kData / f).string() + " > " + (d / "out.txt").string() + " 2>&1";
    EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0) << f << ": " << slurp(d / "out.txt");
  }
  // a scene of its own: the default scene draws a frame (OSMesa, ~1 s)
  const std::string scene =
      write(d, "s.toml",
            "[run]\nt_end = 0\n[tissue]\nkind = \"mesh\"\npath = \"" +
                (kData / "paraview_legacy_ascii.vtk").string() + "\"\n[output]\ncheckpoint = false\n");
  const std::string run = bin + " run " + scene + " --quiet --out " + (d / "run").string() + " > " +
                          (d / "out.txt").string() + " 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(run.c_str())), 0) << slurp(d / "out.txt");
  EXPECT_TRUE(fs::exists(d / "run/tissue_0000.vtu"));
  fs::remove_all(d);
}

// A run's VTU carries the cells' stable ids, parents and birth times: reading it back gives the
// tissue those (not the file's cell order); ids that are not distinct integers are not adopted.
TEST(VtkFormats, ReadingARunsVtuKeepsItsCellIds) {
  const fs::path d = temp_dir();
  Tissue t = Tissue::from_polys(build_block(3, 2, 1));  // six equal cubes: the writer keeps their order
  const int n = t.num_cells();
  std::vector<std::int64_t> id(n), parent(n);
  std::vector<double> birth(n);
  for (int j = 0; j < n; ++j) id[j] = 100 + 3 * j, parent[j] = j == 0 ? -1 : 7, birth[j] = 0.25 * j;
  for (bool ascii : {false, true}) {
    SCOPED_TRACE(ascii ? "ascii" : "binary");
    const std::string path = (d / (ascii ? "ids_a.vtu" : "ids_b.vtu")).string();
    CellFields fields;
    fields.emplace_back("id", std::vector<double>(id.begin(), id.end()));
    export_vtu(path, t.topo, t.X, fields, {ascii, &id, &parent, &birth});
    const LoadedTissue L = load_any(path);
    ASSERT_EQ(L.tissue.num_cells(), n);
    for (int j = 0; j < n; ++j) {
      EXPECT_EQ(L.tissue.state.id[j], id[j]);
      EXPECT_EQ(L.tissue.state.parent[j], parent[j]);
      EXPECT_EQ(L.tissue.state.birth_t[j], birth[j]);
      EXPECT_EQ(L.fields.at("id")[j], static_cast<double>(id[j]));
    }
    EXPECT_EQ(L.tissue.state.next_id, id.back() + 1);  // a new cell would get a fresh id
  }
  // duplicated ids: not ids; the tissue numbers its cells itself
  const std::string dup = (d / "dup.vtu").string();
  CellFields fields;
  fields.emplace_back("id", std::vector<double>(n, 5.0));
  export_vtu(dup, t.topo, t.X, fields, {true, nullptr, nullptr, nullptr});
  const LoadedTissue L = load_any(dup);
  for (int j = 0; j < n; ++j) EXPECT_EQ(L.tissue.state.id[j], j);
  fs::remove_all(d);
}
