// turingvertex render INPUT [--color ...] [--view external|internal] [--size WxH] [--cmap NAME] -o OUT.png|OUT.jpg
// turingvertex movie "FRAMES_GLOB" -o OUT.mp4 [--fps F]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "geometry/geometry.h"
#include "render/movie.h"
#include "render/renderer.h"
#include "src/cli.h"
#include "src/load.h"
#include "src/render_extract.h"
#include "src/scene/module_params.h"
#include "src/vtu_read.h"

namespace {

using tv::InvalidInput;

std::vector<double> parse_list(const std::string& s, std::size_t n, const std::string& opt) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(x))
      throw InvalidInput(opt + ": '" + s + "' is not a list of " + std::to_string(n) + " numbers");
    v.push_back(x);
  }
  if (v.size() != n) throw InvalidInput(opt + ": '" + s + "' needs " + std::to_string(n) + " comma-separated numbers");
  return v;
}

Eigen::Vector3d vec3(const std::string& s, const std::string& opt) {
  const auto v = parse_list(s, 3, opt);
  return {v[0], v[1], v[2]};
}

bool ends_with_ci(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) return false;
  return true;
}

// --color auto: the species the run counts spots of (output.species in the scene.toml beside the
// input) when the input carries it, else activator (species A), else the input's first species,
// else id.
std::string auto_color(const std::string& input, const tv::Tissue& t, const tv::CellFields& fields) {
  const std::string dir = std::filesystem::path(input).parent_path().string();
  std::string run_species;
  try {
    run_species = tv::scene::run_folder_species(dir.empty() ? "." : dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "note: %s (the run's scene is not used for --color auto)\n", e.what());
  }
  return tv::auto_color_field(t, fields, run_species);
}

struct RenderArgs {
  std::string input, output, color = "auto", view = "external", size = "1600x1200";
  std::string cam_dir, cam_pos, target, up, clip, range, colormap, background, label, title;
  double zoom = 1.0, fov = 30.0, time = std::nan(""), edge_width = 1.5;
  int supersample = 1, msaa = 4;
  bool ortho = false, no_edges = false, no_colorbar = false, quiet = false;
};

void add_render_options(CLI::App& app, RenderArgs& a) {
  app.add_option("INPUT", a.input,
                 "tissue: a checkpoint, a VTU written by turingvertex, or a mesh file (OBJ, PLY, OFF...)")
      ->required();
  app.add_option("-o,--output", a.output, "output image: .png, or .jpg/.jpeg (other extensions are refused)")
      ->required();
  app.add_option(
         "--color", a.color,
         "colour field: activator | inhibitor | curvature | id | parent | volume | SPECIES | any VTU cell "
         "field; 'auto' = the species of the run the input lies in (output.species of the scene.toml beside "
         "it), else activator when the input has it, else its first species, else id")
      ->capture_default_str();
  app.add_option("--view", a.view, "external (tissue surface) or internal (cut away by the clip plane)")
      ->capture_default_str();
  app.add_option("--size", a.size, "image size WIDTHxHEIGHT in pixels")->capture_default_str();
  app.add_option("--camera-dir", a.cam_dir, "direction from the tissue towards the camera, x,y,z");
  app.add_option("--camera-pos", a.cam_pos, "camera position x,y,z (overrides --camera-dir)");
  app.add_option("--target", a.target, "point looked at, x,y,z (default: the tissue's centre)");
  app.add_option("--up", a.up, "up direction x,y,z (default 0,0,1)");
  app.add_option("--zoom", a.zoom, "magnification (> 1 closer)")
      ->capture_default_str()
      ->check(tv::cli::finite_in(0, 1e6, true));
  app.add_flag("--ortho", a.ortho, "orthographic projection (default perspective)");
  app.add_option("--fov", a.fov, "perspective field of view in degrees")
      ->capture_default_str()
      ->check(tv::cli::finite_in(0, 179, true));
  app.add_option("--clip", a.clip,
                 "internal view's plane px,py,pz,nx,ny,nz: cells with centroid on the +n side are cut away "
                 "(default: through the centre, facing the camera)");
  app.add_option("--range", a.range,
                 "colour range lo,hi (default: the data's range; symmetric for curvature)");
  app.add_option("--cmap,--colormap", a.colormap,
                 "colour map: white-red | viridis | cividis | magma | diverging | categorical (default: the "
                 "field's own)");
  app.add_option(
      "--label", a.label,
      "colour bar label (default: the field's name); UTF-8, with _x / _{..} subscripts, ^x superscripts, "
      "$..$ italics, e.g. 'ρ_A'");
  app.add_option("--title", a.title, "text at the top left");
  app.add_option("--time", a.time, "draws 't = T' at the top left")->check(tv::cli::finite_in(-1e300, 1e300));
  app.add_option("--background", a.background, "background colour r,g,b in [0,1] (default 1,1,1)");
  app.add_option("--edge-width", a.edge_width, "outline width in pixels of a 1200-pixel-high image")
      ->capture_default_str()
      ->check(tv::cli::finite_in(0, 1000));
  app.add_flag("--no-edges", a.no_edges, "do not outline cell faces");
  app.add_flag("--no-colorbar", a.no_colorbar, "leave the colour bar out");
  app.add_option("--supersample", a.supersample, "supersampling factor (1 = off)")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  app.add_option("--msaa", a.msaa, "multisample count (clamped to the context's maximum)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_flag("-q,--quiet", a.quiet, "no summary line on stderr");
}

// The frame options the arguments ask for (size, view, camera, clip plane, background, outlines,
// labels); the colour scale is set once the field is known.
tv::render::FrameOptions frame_options(const RenderArgs& a) {
  tv::render::FrameOptions opt;
  tv::parse_image_size(a.size, opt.width, opt.height, "--size");
  if (a.view == "external")
    opt.view = tv::render::View::External;
  else if (a.view == "internal")
    opt.view = tv::render::View::Internal;
  else
    throw InvalidInput("--view: '" + a.view + "' is not external or internal");
  if (!a.cam_dir.empty()) opt.camera.direction = vec3(a.cam_dir, "--camera-dir");
  if (!a.cam_pos.empty()) opt.camera.position = vec3(a.cam_pos, "--camera-pos");
  if (!a.target.empty()) opt.camera.target = vec3(a.target, "--target");
  if (!a.up.empty()) opt.camera.up = vec3(a.up, "--up");
  opt.camera.zoom = a.zoom;
  opt.camera.fov_deg = a.fov;
  opt.camera.projection =
      a.ortho ? tv::render::Projection::Orthographic : tv::render::Projection::Perspective;
  if (!a.clip.empty()) {
    const auto c = parse_list(a.clip, 6, "--clip");
    opt.clip.point = Eigen::Vector3d(c[0], c[1], c[2]);
    opt.clip.normal = Eigen::Vector3d(c[3], c[4], c[5]);
  }
  if (!a.background.empty()) {
    const auto b = parse_list(a.background, 3, "--background");
    for (int i = 0; i < 3; ++i) {
      if (b[i] < 0 || b[i] > 1) throw InvalidInput("--background: components must be in [0, 1]");
      opt.background[i] = static_cast<float>(b[i]);
    }
  }
  opt.edges = !a.no_edges;
  opt.edge_width = a.edge_width;
  opt.colorbar = !a.no_colorbar;
  opt.supersample = a.supersample;
  opt.msaa_samples = a.msaa;
  opt.title = a.title;
  if (std::isfinite(a.time)) opt.time = a.time;

  return opt;
}

// The input tissue: a VTU (with its cell fields), or a checkpoint or mesh file (tv::load_any).
tv::Tissue load_input(const std::string& input, tv::CellFields& fields) {
  if (ends_with_ci(input, ".vtu") || ends_with_ci(input, ".vtk")) {
    tv::VtuTissue v = tv::read_vtk_any(input);
    fields = std::move(v.fields);
    return tv::Tissue::from_polys(v.polys, input);
  }
  tv::LoadedTissue L = tv::load_any(input);  // checkpoint or mesh file
  for (auto& [name, v] : L.fields) fields.emplace_back(name, std::move(v));
  return std::move(L.tissue);
}

// Curvature on a tissue without apical faces mixes every surface: say so (unless quiet).
void note_curvature(const RenderArgs& a, const tv::Tissue& tissue, const tv::CellFields& fields) {
  if (a.color == "curvature" && !a.quiet &&
      std::find_if(fields.begin(), fields.end(), [](const auto& f) { return f.first == "curvature"; }) ==
          fields.end() &&
      std::find(tissue.topo.face_kind.begin(), tissue.topo.face_kind.end(), tv::FaceKind::Apical) ==
          tissue.topo.face_kind.end())
    std::fprintf(stderr,
                 "note: %s labels no apical faces (mesh files carry none), so the curvature is that of every "
                 "surface face together; on a vesicle this mixes the outer and the lumen surface\n",
                 a.input.c_str());
}

int run_render(const std::vector<std::string>& args) {
  CLI::App app{
      "Draws a tissue (checkpoint, VTU or mesh file) to a PNG or JPEG, off-screen (OSMesa, no display "
      "needed)",
      "render"};
  RenderArgs a;
  add_render_options(app, a);
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;

  tv::render::image_format_for(a.output);  // refuse an unsupported extension before any work
  tv::render::FrameOptions opt = frame_options(a);

  // Load: VTU (with its cell fields) or a mesh file through assimp.
  const auto t0 = std::chrono::steady_clock::now();
  tv::CellFields fields;
  tv::Tissue tissue = load_input(a.input, fields);
  if (tissue.num_cells() == 0) throw InvalidInput(a.input + ": the tissue has no cells");
  tv::Geometry g;
  tv::compute_geometry(tissue.topo, tissue.X, g);

  if (a.color == "auto") a.color = auto_color(a.input, tissue, fields);
  const tv::ColorField cf = tv::cell_color_field(tissue, g, a.color, fields, a.input);
  note_curvature(a, tissue, fields);
  opt.scale.kind = a.colormap.empty() ? cf.kind : tv::render::parse_colormap(a.colormap, "--cmap");
  if (!a.range.empty()) {
    const auto r = parse_list(a.range, 2, "--range");
    if (!(r[1] > r[0])) throw InvalidInput("--range: hi must be greater than lo");
    opt.scale.lo = r[0], opt.scale.hi = r[1];
  }
  opt.colorbar_label = a.label.empty() ? cf.label : a.label;
  opt.scale.resolve(cf.values.data(), cf.values.data() + cf.values.size());

  const auto t1 = std::chrono::steady_clock::now();
  const tv::render::RenderMesh mesh = tv::extract_render_mesh(tissue.topo, tissue.X, g, cf.values, opt);
  const auto t2 = std::chrono::steady_clock::now();
  tv::render::OffscreenRenderer& renderer = tv::render::thread_renderer();
  const tv::render::Image img = renderer.render(mesh, opt);
  const auto t3 = std::chrono::steady_clock::now();
  tv::render::write_image(a.output, img);
  const auto t4 = std::chrono::steady_clock::now();
  if (!a.quiet) {
    auto ms = [](auto from, auto to) { return std::chrono::duration<double, std::milli>(to - from).count(); };
    std::fprintf(
        stderr,
        "render: %s -> %s (%dx%d, %s by %s, %d cells, %zu triangles, %zu edges; load %.0f ms, extract %.1f "
        "ms, draw %.0f ms, write %.0f ms)\n",
        a.input.c_str(), a.output.c_str(), opt.width, opt.height, a.view.c_str(), a.color.c_str(),
        tissue.num_cells(), mesh.num_triangles(), mesh.num_edges(), ms(t0, t1), ms(t1, t2), ms(t2, t3),
        ms(t3, t4));
  }
  return 0;
}

int run_movie(const std::vector<std::string>& args) {
  CLI::App app{"Encodes PNG frames into an MP4 with ffmpeg (when installed)", "movie"};
  std::string frames, output;
  double fps = 10;
  app.add_option("FRAMES", frames, "a glob of PNG frames, quoted, e.g. 'run/frames/*.png' (name order)")->required();
  app.add_option("-o,--output", output, "output MP4")->required();
  app.add_option("--fps", fps, "frames per second")
      ->capture_default_str()
      ->check(tv::cli::finite_in(0, 1000, true));
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;
  if (!tv::render::ffmpeg_available()) {
    std::cerr << "error: ffmpeg is not installed (not on PATH); cannot make " << output
              << " — the PNG frames are unchanged\n";
    return 1;
  }
  try {
    tv::render::make_movie(frames, output, fps);
  } catch (const std::runtime_error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

const tv::cli::Registrar render_cmd("render", "draws a tissue (checkpoint, VTU or mesh) to a PNG or JPEG, off-screen",
                                    run_render);
const tv::cli::Registrar movie_cmd("movie", "encodes PNG frames into an MP4 with ffmpeg", run_movie);

}  // namespace
