// The renderer, headless (OSMesa): colour maps, the pixels of a known tissue, views, determinism,
// overlays, VTU reading, the command line and its errors, the movie helper.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"
#include "render/camera.h"
#include "render/colormap.h"
#include "render/font.h"
#include "render/movie.h"
#include "render/renderer.h"
#include "src/render_extract.h"
#include "src/run/frames.h"
#include "src/scene/scene.h"
#include "src/vtu_read.h"
#include "tests/test_files.h"

using namespace tv;
using namespace tv::render;
namespace fs = std::filesystem;

namespace {

Geometry geom(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  return g;
}

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("tv_test_render_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

using tv::test::slurp;

// A 2x2x1 block of unit cubes with values 0, 0.25, 0.6, 1 by the cell's (x, y) position,
// seen straight from above (+z) in orthographic projection, colour range [0, 1].
struct BlockScene {
  Tissue t = Tissue::from_polys(build_block(2, 2, 1));
  Geometry g = geom(t);
  std::vector<double> values;
  FrameOptions opt;
  BlockScene() {
    values.resize(t.num_cells());
    for (int j = 0; j < t.num_cells(); ++j) {
      const Vec3 c = g.cell_centroid.col(j);
      const int ix = c.x() > 1, iy = c.y() > 1;
      values[j] = std::array<double, 4>{0.0, 0.25, 0.6, 1.0}[ix + 2 * iy];
    }
    opt.width = 160;
    opt.height = 120;
    opt.camera.direction = Vec3(0, 0, 1);
    opt.camera.up = Vec3(0, 1, 0);
    opt.camera.projection = Projection::Orthographic;
    opt.scale.kind = ColorMapKind::WhiteRed;
    opt.scale.lo = 0.0, opt.scale.hi = 1.0;
    opt.colorbar = false;
    opt.background = {51 / 255.0f, 102 / 255.0f, 153 / 255.0f};  // exact in 8 bits, unlike any cell colour
  }
  RenderMesh mesh() const { return extract_render_mesh(t.topo, t.X, g, values, opt); }
  int cell_at(double x, double y) const {
    for (int j = 0; j < t.num_cells(); ++j)
      if (std::abs(g.cell_centroid(0, j) - x) < 0.01 && std::abs(g.cell_centroid(1, j) - y) < 0.01) return j;
    return -1;
  }
};

// The expected 8-bit colour of a face with world normal n, for base colour c: the shader's lighting
// (the same constants) applied to the colour map's colour; the GPU converts to 8 bits, so a
// channel may differ from the exact value by one rounding step.
void expect_shaded(const Image& img, const Eigen::Vector2d& px, const RGB& base, const Vec3& n_world,
                   const CameraMatrices& M, const char* what) {
  const Vec3 n_cam = M.view.topLeftCorner<3, 3>() * n_world;
  const double k = Lighting::factor(n_cam, Vec3(0, 0, 1));
  const int x = static_cast<int>(px.x()), y = static_cast<int>(px.y());
  ASSERT_TRUE(x >= 0 && y >= 0 && x < img.width && y < img.height) << what;
  const std::uint8_t* p = img.at(x, y);
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(p[d], 255.0 * base[d] * k, 1.0) << what << " channel " << d;
}

bool is_colour(const Image& img, int x, int y, const RGB& c) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) {
    ADD_FAILURE() << "pixel " << x << "," << y << " is outside the image";
    return false;
  }
  const std::uint8_t* p = img.at(x, y);
  return p[0] == to_byte(c[0]) && p[1] == to_byte(c[1]) && p[2] == to_byte(c[2]);
}

}  // namespace

TEST(ColorMap, EndpointsAndCentre) {
  EXPECT_EQ(white_red(0.0), (RGB{1, 1, 1}));
  EXPECT_EQ(white_red(1.0), (RGB{1, 0, 0}));
  EXPECT_EQ(white_red(0.5), (RGB{1, 0.5f, 0.5f}));
  EXPECT_EQ(white_red(-3.0), white_red(0.0));  // clamped
  EXPECT_EQ(white_red(7.0), white_red(1.0));
  EXPECT_EQ(diverging(0.0), (RGB{1, 1, 1}));
  EXPECT_EQ(diverging(-1.0), (RGB{0.23f, 0.30f, 0.75f}));
  EXPECT_EQ(diverging(1.0), (RGB{0.70f, 0.02f, 0.15f}));
  EXPECT_EQ(categorical(7), categorical(7));
  EXPECT_NE(categorical(7), categorical(8));
}

TEST(ColorMap, ScalesMapTheirRange) {
  ColorScale wr{ColorMapKind::WhiteRed, 2.0, 4.0};
  EXPECT_EQ(wr.map(2.0), white_red(0.0));
  EXPECT_EQ(wr.map(4.0), white_red(1.0));
  EXPECT_EQ(wr.map(3.0), white_red(0.5));
  EXPECT_EQ(wr.map(std::nan("")), kNoDataColour);
  // Diverging stays centred on zero even for a lopsided range: 0 is white, +-max|v| the ends.
  ColorScale dv{ColorMapKind::Diverging, -1.0, 3.0};
  EXPECT_EQ(dv.map(0.0), (RGB{1, 1, 1}));
  EXPECT_EQ(dv.map(3.0), diverging(1.0));
  EXPECT_EQ(dv.map(-3.0), diverging(-1.0));
  EXPECT_EQ(dv.map(1.5), diverging(0.5));
  EXPECT_DOUBLE_EQ(dv.bar_lo(), -3.0);
  EXPECT_DOUBLE_EQ(dv.bar_hi(), 3.0);
  // Ranges from data: min..max, or symmetric for the diverging map; NaN ignored.
  const std::vector<double> v = {0.5, std::nan(""), -0.2, 0.1};
  ColorScale a{ColorMapKind::WhiteRed};
  a.resolve(v.data(), v.data() + v.size());
  EXPECT_DOUBLE_EQ(a.lo, -0.2);
  EXPECT_DOUBLE_EQ(a.hi, 0.5);
  ColorScale b{ColorMapKind::Diverging};
  b.resolve(v.data(), v.data() + v.size());
  EXPECT_DOUBLE_EQ(b.lo, -0.5);
  EXPECT_DOUBLE_EQ(b.hi, 0.5);
  // Flat data: a valid range with the value at white.
  const std::vector<double> flat = {2.0, 2.0};
  ColorScale c{ColorMapKind::WhiteRed};
  c.resolve(flat.data(), flat.data() + 2);
  EXPECT_GT(c.hi, c.lo);
  EXPECT_EQ(c.map(2.0), white_red(0.0));
}

TEST(RenderExtract, FaceCountsOfViews) {
  BlockScene s;
  // External: the 16 surface quads of the 2x2x1 block, 4 fan triangles each; 32 of the block's
  // 33 edges (the central vertical edge lies in interior faces only).
  const RenderMesh ext = s.mesh();
  EXPECT_EQ(ext.num_triangles(), 16u * 4u);
  EXPECT_EQ(ext.num_edges(), 32u);
  // Internal, cut at x = 1: the two kept cells show 4 surface faces and their 1 cut face each.
  s.opt.view = View::Internal;
  s.opt.clip.point = Vec3(1, 1, 0.5);
  s.opt.clip.normal = Vec3(1, 0, 0);
  const RenderMesh in = s.mesh();
  EXPECT_EQ(in.num_triangles(), 2u * 5u * 4u);
  for (std::size_t i = 0; i < in.tri_xyz.size() / 3; ++i) EXPECT_LE(in.tri_xyz[3 * i], 1.0f + 1e-6f);
  // Cut faces at x = 1 face +x (outward from the kept cell).
  int cut = 0;
  for (std::size_t t = 0; t < in.num_triangles(); ++t)
    if (in.tri_normal[3 * t] > 0.99f) ++cut;
  EXPECT_EQ(cut, 2 * 4);
  // Fan triangles: the first corner is the face centre (Geometry::face_centre).
  for (std::size_t t = 0; t < ext.num_triangles(); ++t) {
    const Eigen::Vector3f a(&ext.tri_xyz[9 * t]), b(&ext.tri_xyz[9 * t + 3]), c(&ext.tri_xyz[9 * t + 6]);
    const Eigen::Vector3f n(&ext.tri_normal[3 * t]);
    EXPECT_GT((b - a).cross(c - a).dot(n), 0.0f) << "triangle " << t << " wound against its outward normal";
  }
  // The framing sphere is the whole tissue's in both views.
  EXPECT_EQ(in.frame_centre, ext.frame_centre);
  EXPECT_DOUBLE_EQ(in.frame_radius, 1.5);
}

TEST(Render, BlockPixelsMatchColourMapAndBackground) {
  BlockScene s;
  const RenderMesh mesh = s.mesh();
  const Image img = thread_renderer().render(mesh, s.opt);
  ASSERT_EQ(img.width, 160);
  ASSERT_EQ(img.height, 120);
  const CameraMatrices M = frame_camera(s.opt, mesh);
  for (int ix = 0; ix < 2; ++ix)
    for (int iy = 0; iy < 2; ++iy) {
      const int j = s.cell_at(ix + 0.5, iy + 0.5);
      ASSERT_GE(j, 0);
      const Eigen::Vector2d px = project_to_pixel(s.opt, mesh, Vec3(ix + 0.5, iy + 0.5, 1.0));
      expect_shaded(img, px, s.opt.scale.map(s.values[j]), Vec3(0, 0, 1), M, "top face");
    }
  // Every pixel more than 3 pixels (outline width + antialiasing) outside the block's square is background.
  const Eigen::Vector2d p0 = project_to_pixel(s.opt, mesh, Vec3(0, 0, 1)), p1 = project_to_pixel(s.opt, mesh, Vec3(2, 2, 1));
  const double xmin = std::min(p0.x(), p1.x()) - 3, xmax = std::max(p0.x(), p1.x()) + 3;
  const double ymin = std::min(p0.y(), p1.y()) - 3, ymax = std::max(p0.y(), p1.y()) + 3;
  int bg = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (x + 1 < xmin || x > xmax || y + 1 < ymin || y > ymax) {
        EXPECT_TRUE(is_colour(img, x, y, s.opt.background)) << "pixel " << x << "," << y;
        ++bg;
      }
  EXPECT_GT(bg, 160 * 120 / 5);  // a square in a 4:3 frame leaves side bands
}

TEST(Render, PerspectiveObliqueFaceColours) {
  BlockScene s;
  s.opt.camera = CameraOptions{};  // the default oblique perspective camera
  const RenderMesh mesh = s.mesh();
  const Image img = thread_renderer().render(mesh, s.opt);
  const CameraMatrices M = frame_camera(s.opt, mesh);
  for (int ix = 0; ix < 2; ++ix)
    for (int iy = 0; iy < 2; ++iy) {
      const int j = s.cell_at(ix + 0.5, iy + 0.5);
      const Eigen::Vector2d px = project_to_pixel(s.opt, mesh, Vec3(ix + 0.5, iy + 0.5, 1.0));
      expect_shaded(img, px, s.opt.scale.map(s.values[j]), Vec3(0, 0, 1), M, "oblique top face");
    }
  // The side y = 0 faces the default camera (direction has y < 0): its centre shows its cell.
  const int j = s.cell_at(0.5, 0.5);
  expect_shaded(img, project_to_pixel(s.opt, mesh, Vec3(0.5, 0.0, 0.5)), s.opt.scale.map(s.values[j]),
                Vec3(0, -1, 0), M, "side face");
}

TEST(Render, InternalViewRemovesCellsBehindTheClipPlane) {
  BlockScene s;
  s.opt.clip.point = Vec3(1, 1, 0.5);
  s.opt.clip.normal = Vec3(1, 0, 0);  // cells at x = 1.5 are cut away
  const RenderMesh ext_mesh = s.mesh();
  const Image ext = thread_renderer().render(ext_mesh, s.opt);
  s.opt.view = View::Internal;
  const RenderMesh in_mesh = s.mesh();
  const Image in = thread_renderer().render(in_mesh, s.opt);
  const CameraMatrices M = frame_camera(s.opt, ext_mesh);
  for (int iy = 0; iy < 2; ++iy) {
    const int removed = s.cell_at(1.5, 0.5 + iy), kept = s.cell_at(0.5, 0.5 + iy);
    // Each view crops to what it shows, so each has its own projection.
    const Eigen::Vector2d pe = project_to_pixel(s.opt, ext_mesh, Vec3(1.5, 0.5 + iy, 1.0));
    const Eigen::Vector2d pr = project_to_pixel(s.opt, in_mesh, Vec3(1.5, 0.5 + iy, 1.0));
    const Eigen::Vector2d pk = project_to_pixel(s.opt, in_mesh, Vec3(0.5, 0.5 + iy, 1.0));
    expect_shaded(ext, pe, s.opt.scale.map(s.values[removed]), Vec3(0, 0, 1), M, "removed cell, external view");
    EXPECT_TRUE(is_colour(in, int(pr.x()), int(pr.y()), s.opt.background)) << "removed cell still drawn";
    expect_shaded(in, pk, s.opt.scale.map(s.values[kept]), Vec3(0, 0, 1), M, "kept cell, internal view");
  }
}

TEST(Render, SameInputSamePngBytes) {
  BlockScene s;
  s.opt.camera = CameraOptions{};
  s.opt.colorbar = true;
  s.opt.time = 12.5;
  s.opt.colorbar_label = "activator A";
  const fs::path d = temp_dir();
  const RenderMesh mesh = s.mesh();
  render_png(mesh, s.opt, (d / "a.png").string());
  {
    OffscreenRenderer fresh;  // a second context must give the same pixels
    write_png((d / "b.png").string(), fresh.render(mesh, s.opt));
  }
  render_png(mesh, s.opt, (d / "c.png").string());
  const std::string a = slurp(d / "a.png");
  ASSERT_GT(a.size(), 100u);
  EXPECT_EQ(a, slurp(d / "b.png"));
  EXPECT_EQ(a, slurp(d / "c.png"));
  const Image back = read_png((d / "a.png").string());
  EXPECT_EQ(back.width, s.opt.width);
  EXPECT_EQ(back.rgb, thread_renderer().render(mesh, s.opt).rgb);
  fs::remove_all(d);
}

TEST(Render, ColourBarShowsTheScale) {
  BlockScene s;
  s.opt.width = 400;
  s.opt.height = 300;
  s.opt.colorbar = true;
  s.opt.colorbar_label = "activator";
  const Image img = thread_renderer().render(s.mesh(), s.opt);
  const FrameLayout L = frame_layout(s.opt);
  ASSERT_GT(L.bar_x1, L.bar_x0);
  ASSERT_LT(L.bar_x1, s.opt.width);
  const int xm = (L.bar_x0 + L.bar_x1) / 2;
  // The bar's rows are the map at the row centres: the top row ~hi, the bottom row ~lo.
  const int h = L.bar_y1 - L.bar_y0;
  EXPECT_TRUE(is_colour(img, xm, L.bar_y0, s.opt.scale.map(1.0 - 0.5 / h)));
  EXPECT_TRUE(is_colour(img, xm, L.bar_y1 - 1, s.opt.scale.map(0.5 / h)));
  // The scene is framed left of the bar: its right-most drawn pixel is left of the bar.
  const Eigen::Vector2d p = project_to_pixel(s.opt, s.mesh(), Vec3(2, 1, 1));
  EXPECT_LT(p.x(), L.bar_x0);
}

TEST(Render, BadInputIsAClearError) {
  BlockScene s;
  const RenderMesh mesh = s.mesh();
  OffscreenRenderer& r = thread_renderer();
  EXPECT_THROW(r.render(RenderMesh{}, s.opt), InvalidInput);
  FrameOptions o = s.opt;
  o.width = 0;
  EXPECT_THROW(r.render(mesh, o), InvalidInput);
  o = s.opt;
  o.height = r.max_size() + 1;
  EXPECT_THROW(r.render(mesh, o), InvalidInput);
  o = s.opt;
  o.camera.direction = Vec3::Zero();
  EXPECT_THROW(r.render(mesh, o), InvalidInput);
  o = s.opt;
  o.camera.up = Vec3(0, 0, 1);  // parallel to the view direction
  EXPECT_THROW(r.render(mesh, o), InvalidInput);
  EXPECT_THROW(extract_render_mesh(s.t.topo, s.t.X, s.g, std::vector<double>(3), s.opt), InvalidInput);
  // A mesh tissue carries no species: activator is an error that says so; id always works.
  EXPECT_THROW(cell_color_field(s.t, s.g, "activator"), InvalidInput);
  EXPECT_THROW(cell_color_field(s.t, s.g, "no_such_field"), InvalidInput);
  EXPECT_EQ(cell_color_field(s.t, s.g, "id").values.size(), 4u);
  EXPECT_GE(r.max_size(), 4096);
}

TEST(RenderExtract, ColourFieldsFromState) {
  BlockScene s;
  s.t.state.species = {"A", "I"};
  s.t.state.m.resize(2, 4);
  for (int j = 0; j < 4; ++j) s.t.state.m(0, j) = 2.0 * j, s.t.state.m(1, j) = 1.0;
  const ColorField a = cell_color_field(s.t, s.g, "activator");
  for (int j = 0; j < 4; ++j) EXPECT_DOUBLE_EQ(a.values[j], 2.0 * j / s.g.cell_volume[j]);  // rho = m / v
  EXPECT_EQ(a.kind, ColorMapKind::WhiteRed);
  EXPECT_EQ(cell_color_field(s.t, s.g, "I").values, cell_color_field(s.t, s.g, "inhibitor").values);
  const ColorField k = cell_color_field(s.t, s.g, "curvature");
  EXPECT_EQ(k.kind, ColorMapKind::Diverging);
  for (double h : k.values) EXPECT_NEAR(h, 0.0, 1e-12);  // a flat block has no curvature
  EXPECT_EQ(cell_color_field(s.t, s.g, "id").kind, ColorMapKind::Categorical);
}

TEST(VtuRead, RoundTripOfExportVtu) {
  Tissue t = Tissue::from_polys(build_block(3, 2, 2));
  const Geometry g = geom(t);
  std::vector<double> a(t.num_cells()), id(t.num_cells());
  for (int j = 0; j < t.num_cells(); ++j) a[j] = 0.1 * j + 1.0 / 3.0, id[j] = j;
  const fs::path d = temp_dir();
  const std::string path = (d / "t.vtu").string();
  export_vtu(path, t.topo, t.X, {{"conc_A", a}, {"id", id}}, {true});  // ASCII: the text is edited below
  const VtuTissue v = read_vtu(path);
  ASSERT_EQ(v.polys.num_cells(), static_cast<std::size_t>(t.num_cells()));
  ASSERT_EQ(v.fields.size(), 3u);  // and neighbour_count
  EXPECT_EQ(v.fields[0].first, "conc_A");
  EXPECT_EQ(v.fields[0].second, a);  // %.17g is exact
  Tissue back = Tissue::from_polys(v.polys, path);
  const Geometry gb = geom(back);
  EXPECT_EQ(back.topo.num_faces, t.topo.num_faces);
  EXPECT_EQ(back.topo.num_edges(), t.topo.num_edges());
  for (int j = 0; j < t.num_cells(); ++j) EXPECT_NEAR(gb.cell_volume[j], 1.0, 1e-12);
  EXPECT_EQ(cell_color_field(back, gb, "activator", v.fields).values, a);

  // Broken files: truncated, wrong type, missing.
  const std::string doc = slurp(path);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream((d / name).string()) << text;
    return (d / name).string();
  };
  EXPECT_THROW(read_vtu(write("cut.vtu", doc.substr(0, doc.size() / 2))), ReadError);
  std::string bad_type = doc;
  bad_type.replace(bad_type.find("42 "), 2, "12");
  EXPECT_THROW(read_vtu(write("hex.vtu", bad_type)), ReadError);
  std::string bad_index = doc;
  const auto fpos = bad_index.find("Name=\"faces\"");
  const auto first = bad_index.find('\n', fpos) + 1;  // "6 4 a b c d ..." of cell 0
  bad_index.replace(bad_index.find(' ', bad_index.find(' ', first) + 1) + 1, 1, "999");
  EXPECT_THROW(read_vtu(write("index.vtu", bad_index)), InvalidInput);
  EXPECT_THROW(read_vtu((d / "missing.vtu").string()), ReadError);
  EXPECT_THROW(read_vtu(write("notvtk.vtu", "hello")), ReadError);
  fs::remove_all(d);
}

TEST(RenderCli, RendersVtuAndMeshAndRefusesBadInput) {
  const fs::path d = temp_dir();
  Tissue t = Tissue::from_polys(build_block(2, 2, 1));
  std::vector<double> a = {0.0, 0.3, 0.7, 1.0};
  const std::string vtu = (d / "t.vtu").string(), obj = (d / "t.obj").string();
  export_vtu(vtu, t.topo, t.X, {{"conc_A", a}});
  export_obj(obj, t.topo, t.X);
  const std::string bin = TV_BINARY;
  auto run = [&](const std::string& args) {
    const int rc = std::system((bin + " render " + args + " -q > /dev/null 2>&1").c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  const std::string out = (d / "o.png").string();
  EXPECT_EQ(run(vtu + " --color activator --view internal --size 120x90 -o " + out), 0);
  const Image img = read_png(out);
  EXPECT_EQ(img.width, 120);
  EXPECT_EQ(img.height, 90);
  // (each run starts a process that maps OSMesa/LLVM: keep the list short)
  EXPECT_EQ(run(obj + " --color curvature --ortho --camera-dir 0,0,1 --up 0,1,0 --size 64x48 -o " + out), 0);
  EXPECT_EQ(run(obj + " --color activator --size 64x48 -o " + out), 1);  // a mesh carries no species
  EXPECT_EQ(run(vtu + " --color nonsense --size 64x48 -o " + out), 1);
  EXPECT_EQ(run(vtu + " --size 0x48 -o " + out), 1);
  EXPECT_EQ(run((d / "missing.vtu").string() + " -o " + out), 2);
  fs::remove_all(d);
}

TEST(Movie, FramesBecomeAnMp4OrAClearError) {
  const fs::path d = temp_dir();
  BlockScene s;
  s.opt.width = 64, s.opt.height = 48;
  const RenderMesh mesh = s.mesh();
  for (int i = 0; i < 3; ++i) {
    s.opt.camera.zoom = 1.0 + 0.1 * i;
    render_png(mesh, s.opt, (d / ("frame_000" + std::to_string(i) + ".png")).string());
  }
  const std::string out = (d / "m.mp4").string();
  EXPECT_THROW(render::make_movie((d / "none_*.png").string(), out), std::runtime_error);
  if (ffmpeg_available()) {
    render::make_movie((d / "frame_*.png").string(), out, 5.0);
    EXPECT_GT(fs::file_size(out), 100u);
  }
  // Without ffmpeg on PATH: a clear message, not a crash.
  const std::string old_path = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", d.c_str(), 1);
  EXPECT_FALSE(ffmpeg_available());
  try {
    render::make_movie((d / "frame_*.png").string(), out);
    ADD_FAILURE() << "make_movie without ffmpeg did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ffmpeg is not installed"), std::string::npos);
  }
  setenv("PATH", old_path.c_str(), 1);
  fs::remove_all(d);
}

TEST(RenderExtract, ImageSizeParsing) {
  int w = 0, h = 0;
  parse_image_size("640x480", w, h);
  EXPECT_EQ(w, 640);
  EXPECT_EQ(h, 480);
  EXPECT_THROW(parse_image_size("640", w, h), InvalidInput);
  EXPECT_THROW(parse_image_size("0x480", w, h), InvalidInput);
  EXPECT_THROW(parse_image_size("-5x480", w, h), InvalidInput);
  EXPECT_THROW(parse_image_size("12x4a", w, h), InvalidInput);
}

TEST(RenderExtract, VesicleCurvatureIsPositiveOnTheOuterSurface) {
  // A builder vesicle labels its apical (outer) faces: the curvature field is the outer surface's,
  // ~ +1/R with R the apical face centres' mean radius (a sphere's mean curvature).
  Tissue t = Tissue::from_polys(build_vesicle(200, 1));
  const Geometry g = geom(t);
  const ColorField k = cell_color_field(t, g, "curvature");
  double R = 0;
  int n = 0;
  for (int f = 0; f < t.topo.num_faces; ++f)
    if (t.topo.face_kind[f] == FaceKind::Apical) R += g.face_centre.col(f).norm(), ++n;
  R /= n;
  double mean = 0;
  for (double h : k.values) mean += h / k.values.size();
  EXPECT_NEAR(mean, 1.0 / R, 0.1 / R);
}

TEST(Render, TimeLabelDrawsInkOnlyAtTheTopLeft) {
  BlockScene s;
  s.opt.width = 320, s.opt.height = 240;
  const RenderMesh mesh = s.mesh();
  const Image plain = thread_renderer().render(mesh, s.opt);
  s.opt.time = 12.5;
  const Image timed = thread_renderer().render(mesh, s.opt);
  // The label "t = 12.5" (t in italics) sits in its line box at the padded top-left corner; an
  // italic glyph may overhang its advance by a fraction of the em.
  const FrameLayout L = frame_layout(s.opt);
  const int pad = L.text_pad;
  const int x1 = pad + text_width("$t$ = 12.5", L.text_px) + L.text_px / 4;
  const int y1 = pad + text_metrics(L.text_px).height();
  int changed = 0;
  for (int y = 0; y < timed.height; ++y)
    for (int x = 0; x < timed.width; ++x) {
      const bool differs = !std::equal(timed.at(x, y), timed.at(x, y) + 3, plain.at(x, y));
      if (differs) {
        ++changed;
        EXPECT_TRUE(x >= pad - 1 && x < x1 && y >= pad && y < y1) << "ink outside the label box at " << x << "," << y;
      }
    }
  EXPECT_GT(changed, 20);
}

// ---- colour maps from published tables ----

TEST(ColorMap, ViridisAndCividisMatchTheirPublishedValues) {
  // matplotlib's tables (render/colormap_tables.inc): first, 128th and last entries.
  const auto near = [](const RGB& a, const RGB& b, double tol) {
    return std::abs(a[0] - b[0]) <= tol && std::abs(a[1] - b[1]) <= tol && std::abs(a[2] - b[2]) <= tol;
  };
  EXPECT_TRUE(near(viridis(0.0), {0.267004f, 0.004874f, 0.329415f}, 1e-6));
  EXPECT_TRUE(near(viridis(1.0), {0.993248f, 0.906157f, 0.143936f}, 1e-6));
  EXPECT_TRUE(near(cividis(0.0), {0.0f, 0.135112f, 0.304751f}, 1e-6));
  EXPECT_TRUE(near(cividis(1.0), {0.995737f, 0.909344f, 0.217772f}, 1e-6));
  // 0.5 is half-way between entries 127 and 128 (t * 255 = 127.5): their mean.
  EXPECT_TRUE(near(viridis(0.5), {0.5f * (0.128729f + 0.127568f), 0.5f * (0.563265f + 0.566949f),
                                  0.5f * (0.551229f + 0.550556f)}, 1e-6));
  EXPECT_TRUE(near(cividis(0.5), {0.5f * (0.485141f + 0.488697f), 0.5f * (0.482451f + 0.485318f),
                                  0.5f * (0.470384f + 0.471008f)}, 1e-6));
  // Independently, the 8-bit colours the maps are published with: viridis #440154 .. #21918c
  // (matplotlib's viridis(0.5), entry 128) .. #fde725; cividis #00224e .. #fee838. Half an entry
  // step at 0.5 moves a channel by < 1/255.
  const auto hex = [](int r, int g, int b) { return RGB{r / 255.0f, g / 255.0f, b / 255.0f}; };
  EXPECT_TRUE(near(viridis(0.0), hex(0x44, 0x01, 0x54), 0.5 / 255));
  EXPECT_TRUE(near(viridis(0.5), hex(0x21, 0x91, 0x8c), 1.0 / 255));
  EXPECT_TRUE(near(viridis(1.0), hex(0xfd, 0xe7, 0x25), 0.5 / 255));
  EXPECT_TRUE(near(cividis(0.0), hex(0x00, 0x22, 0x4e), 0.5 / 255));
  EXPECT_TRUE(near(cividis(1.0), hex(0xfe, 0xe8, 0x38), 0.5 / 255));
  // Clamped outside [0, 1]; a scale maps its range onto the table.
  EXPECT_EQ(viridis(-1.0), viridis(0.0));
  EXPECT_EQ(cividis(2.0), cividis(1.0));
  ColorScale sc{ColorMapKind::Viridis, 2.0, 4.0};
  EXPECT_EQ(sc.map(2.0), viridis(0.0));
  EXPECT_EQ(sc.map(3.0), viridis(0.5));
  EXPECT_EQ(sc.map(4.0), viridis(1.0));
  EXPECT_NE(magma(0.0), magma(1.0));
  // Names, and a clear error listing them.
  EXPECT_EQ(parse_colormap("cividis", "--cmap"), ColorMapKind::Cividis);
  EXPECT_EQ(parse_colormap("white-red", "--cmap"), ColorMapKind::WhiteRed);
  for (ColorMapKind k : {ColorMapKind::WhiteRed, ColorMapKind::Viridis, ColorMapKind::Cividis, ColorMapKind::Magma,
                         ColorMapKind::Diverging, ColorMapKind::Categorical})
    EXPECT_EQ(parse_colormap(colormap_name(k), "x"), k);
  try {
    parse_colormap("jet", "--cmap");
    ADD_FAILURE() << "jet accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("viridis"), std::string::npos) << e.what();
  }
}

// ---- text ----

namespace {
// Draws `s` at size px on white; returns the image and the ink's bounding box.
struct Inked {
  Image img;
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1, count = 0;
};
Inked ink_of(const std::string& s, int px, int W = 160, int H = 60) {
  Inked r;
  r.img.width = W, r.img.height = H;
  r.img.rgb.assign(3 * W * H, 255);
  draw_text(r.img, 10, 10, s, px, RGB{0, 0, 0});
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (r.img.at(x, y)[0] < 255) {
        ++r.count;
        r.x0 = std::min(r.x0, x), r.x1 = std::max(r.x1, x), r.y0 = std::min(r.y0, y), r.y1 = std::max(r.y1, y);
      }
  return r;
}
}  // namespace

TEST(Text, FreeTypeDrawsGreekSubscriptsAndItalics) {
  set_font_directory("");
  ASSERT_TRUE(freetype_text()) << "DejaVuSans.ttf not found (scripts/setup.sh installs fonts-dejavu-core)";
  const int px = 24;
  const TextMetrics m = text_metrics(px);
  EXPECT_GT(m.ascent, m.cap);
  EXPECT_GT(m.cap, px / 2);
  const Inked rho = ink_of("ρ", px), p = ink_of("p", px);
  // Ink inside the label box [10, 10 + width) x [10, 10 + line height), and a different glyph.
  ASSERT_GT(rho.count, 20);
  EXPECT_GE(rho.x0, 9);
  EXPECT_LE(rho.x1, 10 + text_width("ρ", px));
  EXPECT_GE(rho.y0, 10);
  EXPECT_LT(rho.y1, 10 + m.height());
  EXPECT_NE(rho.img.rgb, p.img.rgb);
  // ρ_A: the A is a subscript, smaller and lower than in ρA; the markup characters draw no ink.
  const Inked sub = ink_of("ρ_A", px), plain = ink_of("ρA", px);
  EXPECT_LT(text_width("ρ_A", px), text_width("ρA", px));
  EXPECT_GT(text_width("ρ_A", px), text_width("ρ", px));
  const int xa = 10 + text_width("ρ", px);
  int top_sub = 1 << 30, top_plain = 1 << 30;
  for (int y = 0; y < 60; ++y)
    for (int x = xa + 1; x < 160; ++x) {
      if (sub.img.at(x, y)[0] < 128) top_sub = std::min(top_sub, y);
      if (plain.img.at(x, y)[0] < 128) top_plain = std::min(top_plain, y);
    }
  EXPECT_GT(top_sub, top_plain + px / 5) << "the subscript's top is not lower";
  EXPECT_GT(text_width("conc\\_A", px), text_width("conc_A", px));  // \_ is a literal underscore
  // Italics: a different drawing of the same letters.
  EXPECT_NE(ink_of("$x$", px).img.rgb, ink_of("x", px).img.rgb);
}

TEST(Text, MissingFontFallsBackToTheBitmapFontWithAWarning) {
  testing::internal::CaptureStderr();
  set_font_directory("/nonexistent_tv_fonts");
  const bool ft = freetype_text();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_FALSE(ft);
  EXPECT_NE(err.find("not found"), std::string::npos) << err;
  EXPECT_NE(err.find("bitmap"), std::string::npos) << err;
  const Inked a = ink_of("P = 1", 20);
  EXPECT_GT(a.count, 20);
  EXPECT_LE(a.x1, 10 + text_width("P = 1", 20));
  set_font_directory("");
  EXPECT_TRUE(freetype_text());
}

// ---- output files ----

TEST(Render, WritesPngOrJpegByExtensionAndRefusesOthers) {
  EXPECT_EQ(image_format_for("a/b.png"), ImageFormat::Png);
  EXPECT_EQ(image_format_for("B.PNG"), ImageFormat::Png);
  EXPECT_EQ(image_format_for("c.jpg"), ImageFormat::Jpeg);
  EXPECT_EQ(image_format_for("d.JPEG"), ImageFormat::Jpeg);
  for (const char* bad : {"e.pdf", "f.svg", "g.tif", "h"}) {
    try {
      image_format_for(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const InvalidInput& e) {
      const std::string w = e.what();
      EXPECT_NE(w.find(bad), std::string::npos) << w;
      EXPECT_NE(w.find(".png, .jpg, .jpeg"), std::string::npos) << w;
    }
  }
  const fs::path d = temp_dir();
  BlockScene s;
  s.opt.colorbar = true;
  s.opt.colorbar_label = "ρ_A";
  const Image img = thread_renderer().render(s.mesh(), s.opt);
  write_image((d / "a.jpg").string(), img);
  write_image((d / "a.png").string(), img);
  EXPECT_EQ(slurp(d / "a.jpg").substr(0, 3), std::string("\xFF\xD8\xFF"));
  EXPECT_EQ(slurp(d / "a.png").substr(1, 3), std::string("PNG"));
  EXPECT_EQ(read_png((d / "a.png").string()).rgb, img.rgb);
  // JPEG at quality 95 without chroma subsampling: close to the image, pixel by pixel.
  const Image j = read_jpeg((d / "a.jpg").string());
  ASSERT_EQ(j.width, img.width);
  ASSERT_EQ(j.height, img.height);
  double err = 0;
  for (std::size_t i = 0; i < img.rgb.size(); ++i) err += std::abs(int(j.rgb[i]) - int(img.rgb[i]));
  EXPECT_LT(err / img.rgb.size(), 3.0);
  EXPECT_THROW(write_image((d / "a.svg").string(), img), InvalidInput);
  EXPECT_FALSE(fs::exists(d / "a.svg"));
  EXPECT_THROW(read_jpeg((d / "a.png").string()), ReadError);
  fs::remove_all(d);
}

TEST(RenderCli, OutputExtensionChoosesTheFormatOrIsRefused) {
  const fs::path d = temp_dir();
  Tissue t = Tissue::from_polys(build_block(2, 2, 1));
  const std::string vtu = (d / "t.vtu").string();
  export_vtu(vtu, t.topo, t.X, {{"conc_A", {0.0, 0.3, 0.7, 1.0}}});
  const std::string bin = TV_BINARY;
  auto run = [&](const std::string& args) {
    const int rc = std::system((bin + " render " + vtu + " --size 64x48 -q " + args + " > " + (d / "err.txt").string() +
                                " 2>&1").c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  EXPECT_EQ(run("--cmap cividis --label 'ρ_A' -o " + (d / "o.JPG").string()), 0);
  EXPECT_EQ(slurp(d / "o.JPG").substr(0, 3), std::string("\xFF\xD8\xFF"));
  EXPECT_EQ(run("--cmap viridis -o " + (d / "o.png").string()), 0);
  EXPECT_EQ(slurp(d / "o.png").substr(1, 3), std::string("PNG"));
  for (const char* bad : {"o.pdf", "o"}) {  // (every extension is tested in-process above)
    EXPECT_EQ(run(std::string("-o ") + (d / bad).string()), 1) << bad;
    EXPECT_NE(slurp(d / "err.txt").find("supported extensions"), std::string::npos) << slurp(d / "err.txt");
    EXPECT_FALSE(fs::exists(d / bad));
  }
  EXPECT_EQ(run("--cmap jet -o " + (d / "o.png").string()), 1);
  EXPECT_NE(slurp(d / "err.txt").find("cividis"), std::string::npos);
  fs::remove_all(d);
}

// ---- a run's frames ----

namespace {
// A 3x3x1 block with a species A whose concentration is `a` (per cell) at positions X * stretch.
void set_state(Tissue& t, const Positions& X0, double stretch, const std::vector<double>& a) {
  t.X = X0 * stretch;
  Geometry g = geom(t);
  t.state.species = {"A"};
  t.state.m.resize(1, t.num_cells());
  for (int j = 0; j < t.num_cells(); ++j) t.state.m(0, j) = a[j] * g.cell_volume[j];
}
}  // namespace

TEST(Frames, RangeAndCameraStayFixedFromTheFirstFrame) {
  const fs::path d = temp_dir();
  Tissue t = Tissue::from_polys(build_block(3, 3, 1));
  const Positions X0 = t.X;
  const int n = t.num_cells();
  std::vector<double> a1(n), a2(n);
  for (int j = 0; j < n; ++j) a1[j] = 0.2 + 0.05 * j, a2[j] = 3.0 * a1[j] + 1.0;  // the pattern strengthens
  auto frames_of = [&](const std::string& keys) {
    scene::Scene sc = scene::Scene::parse("[output.frames]\nsize = \"200x150\"\n" + keys, "test.toml");
    FrameSpec spec = frame_spec(sc);
    std::vector<FrameSpec> after;
    for (int k = 0; k < 2; ++k) {
      set_state(t, X0, k == 0 ? 1.0 : 1.3, k == 0 ? a1 : a2);  // the tissue grows by 30 %
      const Geometry g = geom(t);
      const std::vector<double> v = frame_scalar(spec, t, g, std::vector<double>(n, 0.0));
      write_frame(spec, t, g, v, k, (d / ("f" + std::to_string(k) + ".png")).string());
      after.push_back(spec);
    }
    return after;
  };
  const double lo1 = *std::min_element(a1.begin(), a1.end()), hi1 = *std::max_element(a1.begin(), a1.end());
  // Default (range = first, camera = first): frame 2 is drawn with frame 1's range and camera.
  auto f = frames_of("");
  EXPECT_NEAR(f[0].last_scale.lo, lo1, 1e-12);
  EXPECT_NEAR(f[0].last_scale.hi, hi1, 1e-12);
  EXPECT_EQ(f[1].last_scale.lo, f[0].last_scale.lo);
  EXPECT_EQ(f[1].last_scale.hi, f[0].last_scale.hi);
  EXPECT_EQ(f[1].last_camera.view, f[0].last_camera.view);
  EXPECT_EQ(f[1].last_camera.proj, f[0].last_camera.proj);
  // ... and so the colour bar with its tick labels (right of the scene) has the same pixels.
  const Image i0 = read_png((d / "f0.png").string()), i1 = read_png((d / "f1.png").string());
  render::FrameOptions o = f[0].options;
  const FrameLayout L = frame_layout(o);
  auto bar_region_equal = [&](const Image& x, const Image& y) {
    for (int r = 0; r < x.height; ++r)
      for (int c = L.bar_x0; c < x.width; ++c)  // the scene ends at bar_x0
        if (r > L.text_pad + text_metrics(L.text_px).height() &&  // below the "t = ..." label
            !std::equal(x.at(c, r), x.at(c, r) + 3, y.at(c, r)))
          return false;
    return true;
  };
  EXPECT_TRUE(bar_region_equal(i0, i1));
  // range = auto, camera = auto: each frame its own (the bar's labels and the view change).
  f = frames_of("range = \"auto\"\ncamera = \"auto\"\n");
  EXPECT_GT(f[1].last_scale.hi, f[0].last_scale.hi + 1.0);
  EXPECT_NE(f[1].last_camera.view, f[0].last_camera.view);
  EXPECT_FALSE(bar_region_equal(read_png((d / "f0.png").string()), read_png((d / "f1.png").string())));
  // range = fixed: the given range on every frame, with a colour map from the scene.
  f = frames_of("range = \"fixed\"\nrange_min = 0\nrange_max = 5\ncmap = \"viridis\"\nfps = 24\n");
  EXPECT_EQ(f[0].last_scale.lo, 0.0);
  EXPECT_EQ(f[1].last_scale.hi, 5.0);
  EXPECT_EQ(f[1].last_scale.kind, ColorMapKind::Viridis);
  EXPECT_EQ(f[1].fps, 24.0);
  // Bad frame keys name themselves.
  auto bad = [](const std::string& keys, const std::string& says) {
    try {
      frame_spec(scene::Scene::parse("[output.frames]\n" + keys, "test.toml"));
      ADD_FAILURE() << keys << " accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  bad("range = \"fixed\"\nrange_min = 0\n", "range_max");
  bad("range = \"fixed\"\nrange_min = 2\nrange_max = 1\n", "greater");
  bad("range_min = 2\n", "only with range");
  bad("cmap = \"jet\"\n", "output.frames.cmap");
  fs::remove_all(d);
}
