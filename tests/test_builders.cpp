// Relaxed Voronoi builders (sheet, vesicle, aggregate): counts, normalisation, validity,
// vertex valences, face kinds, determinism, OBJ round trip, and the generate command.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"
#include "geometry/validity.h"
#include "src/load.h"

using namespace tv;

namespace {

Geometry geom(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  return g;
}

std::string problems(const ValidityReport& r) {
  std::string s;
  for (const auto& p : r.problems) s += "\n  " + p;
  return s;
}

// Vertices lying on at least one face of the given kind that is on the tissue surface.
std::vector<char> on_surface(const Compiled& c, FaceKind only = FaceKind::Unknown, bool any_kind = true) {
  std::vector<char> s(c.num_vertices, 0);
  for (int f = 0; f < c.num_faces; ++f)
    if (c.is_surface_face(f) && (any_kind || c.face_kind[f] == only))
      for (int q = c.face_ptr[f]; q < c.face_ptr[f + 1]; ++q) s[c.face_vtx[q]] = 1;
  return s;
}

void expect_one_apical_one_basal(const Compiled& c) {
  for (int j = 0; j < c.num_cells; ++j) {
    int ap = 0, ba = 0;
    for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
      const FaceKind k = c.face_kind[c.cell_face[p]];
      ap += k == FaceKind::Apical;
      ba += k == FaceKind::Basal;
      EXPECT_NE(k, FaceKind::Unknown) << "cell " << j;
    }
    EXPECT_EQ(ap, 1) << "cell " << j;
    EXPECT_EQ(ba, 1) << "cell " << j;
  }
  for (int f = 0; f < c.num_faces; ++f)
    if (c.face_kind[f] == FaceKind::Apical || c.face_kind[f] == FaceKind::Basal) {
      EXPECT_TRUE(c.is_surface_face(f)) << "apical/basal face " << f << " is shared by two cells";
    }
}

// The normalisation is one exact rescaling, so the mean volume is 1 up to rounding (the brief asks
// for 1 %; we hold it to 1e-9).
void expect_unit_mean_volume(const Tissue& t) {
  const Geometry g = geom(t);
  EXPECT_NEAR(g.cell_volume.mean(), 1.0, 1e-9);
  EXPECT_GT(g.cell_volume.minCoeff(), 0.0);
}

std::set<std::pair<int, int>> adjacency(const Compiled& c) {
  std::set<std::pair<int, int>> a;
  for (int f : c.interior_faces)
    a.emplace(std::min(c.face_cell0[f], c.face_cell1[f]), std::max(c.face_cell0[f], c.face_cell1[f]));
  return a;
}

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("tv_test_builders_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

// OBJ export -> assimp import -> map: same topology, coordinates within float rounding.
void expect_obj_round_trip(const PolyTissue& p, const std::string& name) {
  const Tissue t = Tissue::from_polys(p, name);
  const auto path = scratch(name + ".obj");
  export_obj(path.string(), t.topo, t.X, &t.state.id);
  const PolyTissue q = import_tissue(path.string());
  const Tissue u = Tissue::from_polys(q, path.string());
  std::filesystem::remove(path);
  ASSERT_EQ(u.topo.num_cells, t.topo.num_cells);
  EXPECT_EQ(u.topo.num_faces, t.topo.num_faces);
  EXPECT_EQ(u.topo.num_edges(), t.topo.num_edges());
  ASSERT_EQ(u.topo.num_vertices, t.topo.num_vertices);
  // assimp reads 32-bit floats (its own decimal parser, not always correctly rounded): each
  // imported vertex must lie within a few float ulps (2^-24 relative) of exactly one original.
  const double scale = t.X.cwiseAbs().maxCoeff();
  const double ulp = scale * std::ldexp(1.0, -24);
  std::vector<int> orig(u.num_vertices(), -1);
  std::vector<std::pair<double, int>> by_x;  // originals sorted by x, searched in a window
  for (int w = 0; w < t.num_vertices(); ++w) by_x.emplace_back(t.X(0, w), w);
  std::sort(by_x.begin(), by_x.end());
  const double window = 100 * ulp;
  for (int v = 0; v < u.num_vertices(); ++v) {
    double best = 1e300, second = 1e300;
    auto it = std::lower_bound(by_x.begin(), by_x.end(), std::make_pair(u.X(0, v) - window, -1));
    for (; it != by_x.end() && it->first <= u.X(0, v) + window; ++it) {
      const double d = (u.X.col(v) - t.X.col(it->second)).cwiseAbs().maxCoeff();
      if (d < best) {
        second = best;
        best = d;
        orig[v] = it->second;
      } else if (d < second) {
        second = d;
      }
    }
    EXPECT_LE(best, 4 * ulp) << "imported vertex " << v;
    EXPECT_GT(second, window) << "imported vertex " << v << " is ambiguous";
  }
  // cells matched by their vertex sets, then the same pairs of cells share a face
  auto cell_key = [](const Compiled& c, int j, const std::function<int(int)>& map) {
    std::vector<int> k;
    for (int i = c.cellv_ptr[j]; i < c.cellv_ptr[j + 1]; ++i) k.push_back(map(c.cellv_idx[i]));
    std::sort(k.begin(), k.end());
    return k;
  };
  std::map<std::vector<int>, int> orig_cell;
  for (int j = 0; j < t.topo.num_cells; ++j) orig_cell[cell_key(t.topo, j, [](int v) { return v; })] = j;
  std::vector<int> cell_map(u.topo.num_cells, -1);
  for (int j = 0; j < u.topo.num_cells; ++j) {
    auto it = orig_cell.find(cell_key(u.topo, j, [&](int v) { return orig[v]; }));
    ASSERT_NE(it, orig_cell.end()) << "imported cell " << j << " matches no original cell";
    cell_map[j] = it->second;
  }
  std::set<std::pair<int, int>> mapped;
  for (const auto& [a, b] : adjacency(u.topo))
    mapped.emplace(std::min(cell_map[a], cell_map[b]), std::max(cell_map[a], cell_map[b]));
  EXPECT_EQ(mapped, adjacency(t.topo));
}

// Shortest edge of the tissue, optionally only among edges with both ends off the surface.
double shortest_edge(const Tissue& t, const std::vector<char>* skip = nullptr) {
  double m = 1e300;
  for (int e = 0; e < t.topo.num_edges(); ++e) {
    const int a = t.topo.edge_a[e], b = t.topo.edge_b[e];
    if (skip && ((*skip)[a] || (*skip)[b])) continue;
    m = std::min(m, (t.X.col(a) - t.X.col(b)).norm());
  }
  return m;
}

// docs/model.md's reconnection threshold: an initial tissue should not start with edges below it.
constexpr double kReconnectionThreshold = 0.05;

int run_cli(const std::string& args) {
  const std::string cmd = std::string(TV_BINARY) + " " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

TEST(Builders, Vesicle) {
  const int n = 200;
  const Tissue t = Tissue::from_polys(build_vesicle(n, 1), "vesicle");
  ASSERT_EQ(t.num_cells(), n);
  expect_unit_mean_volume(t);
  const ValidityReport r = check_tissue(t);
  EXPECT_TRUE(r.valid) << problems(r);
  for (int v = 0; v < t.num_vertices(); ++v) ASSERT_EQ(t.topo.vertex_cell_count[v], 3) << "vertex " << v;
  expect_one_apical_one_basal(t.topo);
  // apical faces look away from the lumen, basal faces into it; lateral faces are all shared
  const Geometry g = geom(t);
  const Vec3 centre = t.X.rowwise().mean();
  for (int f = 0; f < t.topo.num_faces; ++f) {
    const Vec3 out = outward_normal(t.topo, g, f, t.topo.face_cell0[f]);
    const Vec3 radial = (g.face_centre.col(f) - centre).normalized();
    if (t.topo.face_kind[f] == FaceKind::Apical) {
      EXPECT_GT(out.dot(radial), 0.9) << "face " << f;
    }
    if (t.topo.face_kind[f] == FaceKind::Basal) {
      EXPECT_LT(out.dot(radial), -0.9) << "face " << f;
    }
    if (t.topo.face_kind[f] == FaceKind::Lateral) {
      EXPECT_FALSE(t.topo.is_surface_face(f)) << "face " << f;
    }
  }
  // closed monolayer: each cell's lateral faces are its neighbours, V - E + F = 2 on the apical sphere
  const int vor_vertices = t.num_vertices() / 2, vor_edges = (t.topo.num_faces - 2 * n);
  EXPECT_EQ(vor_vertices - vor_edges + n, 2);
  EXPECT_GT(shortest_edge(t), kReconnectionThreshold);
}

TEST(Builders, Sheet) {
  const int n = 200;
  const Tissue t = Tissue::from_polys(build_sheet(n, 1), "sheet");
  ASSERT_EQ(t.num_cells(), n);
  expect_unit_mean_volume(t);
  const ValidityReport r = check_tissue(t);
  EXPECT_TRUE(r.valid) << problems(r);
  expect_one_apical_one_basal(t.topo);
  // vertices off the rim (not on a lateral surface face) are in exactly 3 cells, rim ones in 1 or 2
  const auto rim = on_surface(t.topo, FaceKind::Lateral, false);
  int interior = 0;
  for (int v = 0; v < t.num_vertices(); ++v) {
    if (rim[v]) {
      EXPECT_LE(t.topo.vertex_cell_count[v], 2) << "rim vertex " << v;
    } else {
      EXPECT_EQ(t.topo.vertex_cell_count[v], 3) << "vertex " << v;
      ++interior;
    }
  }
  EXPECT_GT(interior, t.num_vertices() / 2);
  EXPECT_GT(shortest_edge(t), kReconnectionThreshold);
  // flat: apical faces face +z, basal -z, all at two heights
  const Geometry g = geom(t);
  for (int f = 0; f < t.topo.num_faces; ++f) {
    const Vec3 out = outward_normal(t.topo, g, f, t.topo.face_cell0[f]);
    if (t.topo.face_kind[f] == FaceKind::Apical) {
      EXPECT_GT(out.z(), 1 - 1e-12) << "face " << f;
    }
    if (t.topo.face_kind[f] == FaceKind::Basal) {
      EXPECT_LT(out.z(), -1 + 1e-12) << "face " << f;
    }
    if (t.topo.face_kind[f] == FaceKind::Lateral) {
      EXPECT_LT(std::abs(out.z()), 1e-12) << "face " << f;
    }
  }
}

TEST(Builders, Aggregate) {
  const int n = 200;
  const Tissue t = Tissue::from_polys(build_aggregate(n, 1), "aggregate");
  ASSERT_EQ(t.num_cells(), n);
  expect_unit_mean_volume(t);
  const ValidityReport r = check_tissue(t);
  EXPECT_TRUE(r.valid) << problems(r);
  const auto surf = on_surface(t.topo);
  int interior = 0;
  for (int v = 0; v < t.num_vertices(); ++v) {
    EXPECT_GE(t.topo.vertex_cell_count[v], 1);
    EXPECT_LE(t.topo.vertex_cell_count[v], surf[v] ? 3 : 4) << "vertex " << v;
    if (!surf[v]) {
      EXPECT_EQ(t.topo.vertex_cell_count[v], 4) << "interior vertex " << v;
      ++interior;
    }
  }
  EXPECT_GT(interior, 0);
  EXPECT_GT(shortest_edge(t, &surf), kReconnectionThreshold);
  // Faces between two cells are planar Voronoi faces, and both cells lie on their own side:
  // every vertex of cell0 behind the plane and of cell1 in front (convex cells).
  const Geometry g = geom(t);
  const double tol = 1e-9 * t.X.cwiseAbs().maxCoeff();
  for (int f : t.topo.interior_faces) {
    const Vec3 nrm = g.face_vector.col(f).normalized(), o = g.face_centre.col(f);
    for (int side : {0, 1}) {
      const int cell = side == 0 ? t.topo.face_cell0[f] : t.topo.face_cell1[f];
      for (int p = t.topo.cellv_ptr[cell]; p < t.topo.cellv_ptr[cell + 1]; ++p) {
        const double d = nrm.dot(t.X.col(t.topo.cellv_idx[p]) - o);
        if (side == 0)
          ASSERT_LT(d, tol) << "cell " << cell << " not convex at face " << f;
        else
          ASSERT_GT(d, -tol) << "cell " << cell << " not convex at face " << f;
      }
    }
  }
  // roughly a ball: the surface vertices' distances from the centre spread by less than one cell
  // diameter (cells have volume 1, diameter ~1.24) around the mean radius
  const Vec3 centre = t.X.rowwise().mean();
  double rmin = 1e300, rmax = 0;
  for (int v = 0; v < t.num_vertices(); ++v)
    if (surf[v]) {
      const double rr = (t.X.col(v) - centre).norm();
      rmin = std::min(rmin, rr);
      rmax = std::max(rmax, rr);
    }
  EXPECT_LT(rmax - rmin, 1.24);
}

TEST(Builders, SmallTissuesAreValid) {
  for (int n : {1, 2, 3, 5, 8}) {
    for (std::uint64_t seed : {1u, 2u}) {
      const Tissue s = Tissue::from_polys(build_sheet(n, seed));
      EXPECT_EQ(s.num_cells(), n);
      EXPECT_TRUE(check_tissue(s).valid) << "sheet " << n << " seed " << seed << problems(check_tissue(s));
      const Tissue a = Tissue::from_polys(build_aggregate(n, seed));
      EXPECT_EQ(a.num_cells(), n);
      EXPECT_TRUE(check_tissue(a).valid) << "aggregate " << n << " seed " << seed << problems(check_tissue(a));
      if (n >= 4) {
        const Tissue v = Tissue::from_polys(build_vesicle(n, seed));
        EXPECT_EQ(v.num_cells(), n);
        EXPECT_TRUE(check_tissue(v).valid) << "vesicle " << n << " seed " << seed << problems(check_tissue(v));
      }
    }
  }
  EXPECT_THROW(build_vesicle(3, 1), InvalidInput);
  EXPECT_THROW(build_sheet(0, 1), InvalidInput);
  EXPECT_THROW(build_aggregate(-1, 1), InvalidInput);
}

TEST(Builders, DeterministicBySeed) {
  using Builder = PolyTissue (*)(int, std::uint64_t, CellOrder);
  for (Builder b : {Builder(build_sheet), Builder(build_vesicle), Builder(build_aggregate)}) {
    const PolyTissue x = b(30, 7, CellOrder::Spatial), y = b(30, 7, CellOrder::Spatial), z = b(30, 8, CellOrder::Spatial);
    ASSERT_EQ(x.points.size(), y.points.size());
    for (std::size_t v = 0; v < x.points.size(); ++v) ASSERT_EQ(x.points[v], y.points[v]) << "point " << v;
    EXPECT_EQ(x.cells, y.cells);
    EXPECT_EQ(x.kinds, y.kinds);
    EXPECT_FALSE(x.points.size() == z.points.size() && x.points == z.points) << "seed ignored";
  }
}

namespace {

// FNV-1a 64 over the points' bit patterns, then every cell's faces (kind, size, vertex ids).
std::uint64_t tissue_hash(const PolyTissue& t) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  auto mix = [&h](std::uint64_t x) {
    for (int b = 0; b < 8; ++b) {
      h ^= (x >> (8 * b)) & 0xffu;
      h *= 0x100000001b3ull;
    }
  };
  mix(t.points.size());
  for (const auto& p : t.points)
    for (int k = 0; k < 3; ++k) {
      std::uint64_t bits;
      const double d = p[k];
      std::memcpy(&bits, &d, sizeof bits);
      mix(bits);
    }
  mix(t.cells.size());
  for (std::size_t c = 0; c < t.cells.size(); ++c) {
    mix(t.cells[c].size());
    for (std::size_t f = 0; f < t.cells[c].size(); ++f) {
      mix(static_cast<std::uint64_t>(t.kinds[c][f]));
      mix(t.cells[c][f].size());
      for (int v : t.cells[c][f]) mix(static_cast<std::uint64_t>(v));
    }
  }
  return h;
}

}  // namespace

// Generated tissues are the initial conditions of every figure and seed study, so a faster
// builder must give the same bits. The expected hashes are those of the old builders: main
// 22a1718's geometry/builders.cpp (vesicle: a CGAL Triangulation_3 hull rebuilt at each Lloyd
// iteration), compiled alone and linked in place of the new one, hashed by this same function.
// They number cells in the seeds' order (CellOrder::Seeds); the spatial order, the default since,
// is checked against them below (Builders.SpatialOrderRenumbersOnly).
// vesicle 500 runs the kept hull repaired by flips; vesicle 4 is the smallest (every vertex of
// degree 3, where no flip is possible). The same 22a1718 binary's `generate`
// OBJ files were also compared byte for byte (docs/builders.md).
TEST(Builders, OutputMatchesOldBuilder) {
  EXPECT_EQ(tissue_hash(build_vesicle(500, 2, CellOrder::Seeds)), 0x7edaa28456a4a222ull);
  EXPECT_EQ(tissue_hash(build_vesicle(4, 1, CellOrder::Seeds)), 0x98ec2ab8a4494b70ull);
  EXPECT_EQ(tissue_hash(build_sheet(200, 1, CellOrder::Seeds)), 0x311fc9ee6a69f7d2ull);
  EXPECT_EQ(tissue_hash(build_aggregate(150, 1, CellOrder::Seeds)), 0xbb4c49c514ec10c7ull);
}

namespace {

// A tissue's cells as numbering-free keys: each face as its loop of point coordinates rotated to
// start at its smallest (bitwise) point, with its kind; the faces of a cell and then the cells
// sorted. Two tissues with the same key differ only by the numbering of cells and points.
using FaceKey = std::pair<int, std::vector<std::array<double, 3>>>;
std::vector<std::vector<FaceKey>> numbering_free(const PolyTissue& t) {
  std::vector<std::vector<FaceKey>> cells;
  for (std::size_t c = 0; c < t.cells.size(); ++c) {
    std::vector<FaceKey> faces;
    for (std::size_t f = 0; f < t.cells[c].size(); ++f) {
      std::vector<std::array<double, 3>> loop;
      for (int v : t.cells[c][f]) loop.push_back({t.points[v].x(), t.points[v].y(), t.points[v].z()});
      std::rotate(loop.begin(), std::min_element(loop.begin(), loop.end()), loop.end());
      faces.emplace_back(t.kinds.empty() ? -1 : static_cast<int>(t.kinds[c][f]), std::move(loop));
    }
    std::sort(faces.begin(), faces.end());
    cells.push_back(std::move(faces));
  }
  std::sort(cells.begin(), cells.end());
  return cells;
}

// The share of cells with a point that a cell of the other half of the cell order (cells
// [0, n/2) and [n/2, n)) also has: what two threads on the two halves of the faces share.
double cells_across_halves(const PolyTissue& t) {
  const std::size_t n = t.cells.size();
  std::vector<int> seen(t.points.size(), 0);  // bit 1: first half, bit 2: second half
  for (std::size_t c = 0; c < n; ++c)
    for (const auto& l : t.cells[c])
      for (int v : l) seen[v] |= c < n / 2 ? 1 : 2;
  int across = 0;
  for (const auto& cell : t.cells) {
    bool a = false;
    for (const auto& l : cell)
      for (int v : l) a = a || seen[v] == 3;
    across += a;
  }
  return static_cast<double>(across) / static_cast<double>(n);
}

}  // namespace

// The spatial order is a renumbering of the seeds' order (the same cells, faces, kinds and point
// coordinates, bit for bit), and a spatial one. Its first split is the plane through the middle
// of the centroids' bounding box (the Morton key's top bit), so the cells that share a point with
// the other half are those beside that plane's cut, one layer on each side: a cut through a
// vesicle's shell of n cells (area 4 pi R^2 = n a^2) crosses ~2 pi R / a = sqrt(pi n) cells per
// side, through an aggregate's ball of n cells (volume n a^3) ~pi R^2 / a^2 = pi (3 n / 4 pi)^(2/3),
// through a sheet's disc ~2 R / a = 2 sqrt(n / pi). The bound is twice the two layers' share of the
// cells: the halves split the curve by count, so they follow the plane only roughly, and cells
// touching the other side at a single vertex count too (measured 1.15, 1.13 and 1.7 times the
// estimate for vesicle, aggregate and sheet at n = 500). In the seeds' order almost every cell is
// beside a cell of the other half (random halves), so the test can fail.
TEST(Builders, SpatialOrderRenumbersOnly) {
  struct Case {
    const char* name;
    PolyTissue seeds, spatial;
    double cut_cells;
  };
  const int n = 500;
  const double pi = std::acos(-1.0);
  const Case cases[] = {
      {"vesicle", build_vesicle(n, 2, CellOrder::Seeds), build_vesicle(n, 2), std::sqrt(pi * n)},
      {"aggregate", build_aggregate(n, 2, CellOrder::Seeds), build_aggregate(n, 2),
       pi * std::pow(3.0 * n / (4 * pi), 2.0 / 3.0)},
      {"sheet", build_sheet(n, 2, CellOrder::Seeds), build_sheet(n, 2), 2 * std::sqrt(n / pi)},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    ASSERT_EQ(c.spatial.cells.size(), c.seeds.cells.size());
    ASSERT_EQ(c.spatial.points.size(), c.seeds.points.size());
    EXPECT_TRUE(numbering_free(c.spatial) == numbering_free(c.seeds)) << "not a renumbering";
    const double n_cells = static_cast<double>(c.spatial.cells.size());
    const double bound = 2 * 2 * c.cut_cells / n_cells;
    const double spatial = cells_across_halves(c.spatial), seeds = cells_across_halves(c.seeds);
    std::cout << "[ info ] " << c.name << ": cells beside the other half " << spatial << " (bound " << bound
              << "), seeds' order " << seeds << "\n";
    EXPECT_LT(spatial, bound);
    EXPECT_GT(seeds, 0.5);
    PolyTissue again = c.seeds;
    order_spatially(again);
    EXPECT_EQ(tissue_hash(again), tissue_hash(c.spatial));
  }
}

TEST(Builders, ObjRoundTrip) {
  expect_obj_round_trip(build_sheet(200, 3), "sheet");
  expect_obj_round_trip(build_vesicle(200, 3), "vesicle");
  expect_obj_round_trip(build_aggregate(200, 3), "aggregate");
  std::filesystem::remove_all(scratch("x").parent_path());
}

TEST(Builders, GenerateCommand) {
  const auto out = scratch("gen.obj");
  ASSERT_EQ(run_cli("generate vesicle --cells 50 --seed 3 -o " + out.string()), 0);
  const PolyTissue q = import_tissue(out.string());
  EXPECT_EQ(q.num_cells(), 50u);
  // the binary writes the same tissue as the library for the same seed
  const Tissue t = Tissue::from_polys(build_vesicle(50, 3));
  EXPECT_EQ(q.points.size(), static_cast<std::size_t>(t.num_vertices()));
  // --order: spatial (the default) or input (the seeds' order), each the library's numbering
  for (const CellOrder order : {CellOrder::Spatial, CellOrder::Seeds}) {
    const std::string flag = order == CellOrder::Seeds ? " --order input" : " --order spatial";
    ASSERT_EQ(run_cli("generate vesicle --cells 50 --seed 3" + flag + " -o " + out.string()), 0) << flag;
    const PolyTissue r = import_tissue(out.string());
    const PolyTissue lib = build_vesicle(50, 3, order);
    ASSERT_EQ(r.points.size(), lib.points.size()) << flag;
    double worst = 0;
    for (std::size_t v = 0; v < lib.points.size(); ++v) worst = std::max(worst, (r.points[v] - lib.points[v]).norm());
    EXPECT_EQ(worst, 0.0) << flag << ": the file's points are the library's, in its order";
    // the cells in the library's order (each cell's vertex set; the writer orders faces its own way)
    ASSERT_EQ(r.cells.size(), lib.cells.size()) << flag;
    for (std::size_t c = 0; c < lib.cells.size(); ++c) {
      std::set<int> a, b;
      for (const auto& l : r.cells[c]) a.insert(l.begin(), l.end());
      for (const auto& l : lib.cells[c]) b.insert(l.begin(), l.end());
      ASSERT_EQ(a, b) << flag << ": cell " << c;
    }
  }
  EXPECT_EQ(run_cli("generate vesicle --cells 50 --order random -o " + out.string()), 2);
  EXPECT_EQ(run_cli("generate blob --cells 50 -o " + out.string()), 2);
  EXPECT_EQ(run_cli("generate sheet --cells 0 -o " + out.string()), 1);
  EXPECT_EQ(run_cli("generate vesicle --cells 3 -o " + out.string()), 1);
  EXPECT_EQ(run_cli("generate sheet --cells 10 -o /nonexistent_dir_tv/x.obj"), 3);  // WriteError
  EXPECT_EQ(run_cli("generate sheet -o " + out.string()), 2);  // --cells missing
  // an extension it does not write is refused (before: -o x.stl wrote OBJ text into x.stl)
  const auto stl = scratch("gen.stl");
  EXPECT_EQ(run_cli("generate sheet --cells 10 -o " + stl.string()), 2);
  EXPECT_FALSE(std::filesystem::exists(stl));
  // the formats it writes come back as the same tissue (glTF/3MF triangulated, merged on import)
  for (const char* ext : {"glb", "vtu"}) {
    const auto f = scratch(std::string("gen.") + ext);
    ASSERT_EQ(run_cli("generate sheet --cells 12 -o " + f.string()), 0) << ext;
    const Tissue r = load_any(f.string()).tissue;
    const Tissue s0 = Tissue::from_polys(build_sheet(12, 1));
    EXPECT_EQ(r.topo.num_cells, 12) << ext;
    EXPECT_EQ(r.topo.num_faces, s0.topo.num_faces) << ext;
    EXPECT_EQ(r.topo.interior_faces.size(), s0.topo.interior_faces.size()) << ext;
  }
  std::filesystem::remove_all(out.parent_path());
}
