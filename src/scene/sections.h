// The parameter tables of the scene sections that are not a physics module's own Params:
// [run], [tissue], [division], [reconnection], [output], [output.frames] (src/param_table.h). Each
// key is declared once in src/scene/sections.cpp; the defaults are the member initialisers below.
// The schema (src/scene/scene.cpp), `run --keys` and src/scene/module_params.h read them.
#pragma once
#include <optional>
#include <string>

#include "geometry/topology.h"
#include "src/param_table.h"

namespace tv {

// output.frames.range: "first" = the first frame's data range, kept for every later frame;
// "fixed" = range_min..range_max; "auto" = each frame its own (the colour bar then rescales).
enum class FrameRange { First, Fixed, Auto };
// output.frames.camera: "first" = the first frame's framing, kept (a growing tissue may leave the
// frame: zoom < 1 leaves room); "auto" = each frame framed anew (the view zooms as it grows).
enum class FrameCamera { First, Auto };

}  // namespace tv

namespace tv::scene {

enum class TissueKind { Sheet, Vesicle, Aggregate, Block, Mesh, Checkpoint };
enum class InitialVeq { Auto, One, Volume, Cycle, Keep };
enum class Restart { Continue, New };
enum class CellNumbering { Auto, Spatial, Input };
enum class VtuFormat { Binary, Ascii };
enum class FrameView { External, Internal };

}  // namespace tv::scene

namespace tv::param {
template <>
struct ChoiceNames<scene::TissueKind> {
  static constexpr const char* names[] = {"sheet", "vesicle", "aggregate", "block", "mesh", "checkpoint"};
  static constexpr std::pair<const char*, scene::TissueKind> aliases[] = {{nullptr, {}}};
};
template <>
struct ChoiceNames<scene::InitialVeq> {
  static constexpr const char* names[] = {"auto", "one", "volume", "cycle", "keep"};
  static constexpr std::pair<const char*, scene::InitialVeq> aliases[] = {{nullptr, {}}};
};
template <>
struct ChoiceNames<scene::Restart> {
  static constexpr const char* names[] = {"continue", "new"};
  static constexpr std::pair<const char*, scene::Restart> aliases[] = {{nullptr, {}}};
};
template <>
struct ChoiceNames<scene::CellNumbering> {
  static constexpr const char* names[] = {"auto", "spatial", "input"};
  static constexpr std::pair<const char*, scene::CellNumbering> aliases[] = {{nullptr, {}}};
};
template <>
struct ChoiceNames<scene::VtuFormat> {
  static constexpr const char* names[] = {"binary", "ascii"};
  static constexpr std::pair<const char*, scene::VtuFormat> aliases[] = {{nullptr, {}}};
};
template <>
struct ChoiceNames<scene::FrameView> {
  static constexpr const char* names[] = {"external", "internal"};
  static constexpr std::pair<const char*, scene::FrameView> aliases[] = {{nullptr, {}}};
};
template <>
struct ChoiceNames<FrameRange> {
  static constexpr const char* names[] = {"first", "fixed", "auto"};
  static constexpr std::pair<const char*, FrameRange> aliases[] = {{nullptr, {}}};
};
template <>
struct ChoiceNames<FrameCamera> {
  static constexpr const char* names[] = {"first", "auto"};
  static constexpr std::pair<const char*, FrameCamera> aliases[] = {{nullptr, {}}};
};
}  // namespace tv::param

namespace tv::scene {

struct RunParams {
  double t_end = 10;
  long seed = 1;
  std::string name = "run";
  double dt = 0.005;
  double progress_every = 30;
  int threads = 0;
  long stop_cells = 0;  // the paper's stage: end at this many cells (0 = off)
};

struct TissueParams {
  param::Choice<TissueKind> kind = TissueKind::Sheet;
  int cells = 200;
  std::string path;
  double scale = 1;
  param::Choice<InitialVeq> v_eq = InitialVeq::Auto;
  param::Choice<Restart> restart = Restart::Continue;
  param::Choice<CellNumbering> order = CellNumbering::Auto;
};

struct ReconnectionParams {
  double dl_th = topo::ReconnectionParams{}.dl_th;
  double interval = 1;
  double crossing = 0.5;
  bool log = false;
  topo::ReconnectionParams topology() const {  // the passes' parameters
    topo::ReconnectionParams p;
    p.dl_th = dl_th;
    p.log_ops = log;
    return p;
  }
};

struct OutputParams {
  std::string dir;
  double every = 1;
  bool cells = true;
  bool adjacency = true;
  std::string species = "A";
  bool vtu = true;
  param::Choice<VtuFormat> vtu_format = VtuFormat::Binary;
  bool checkpoint = true;
};

struct FramesParams {
  std::optional<double> every;  // default output.every
  std::string color = "activator";
  param::Choice<FrameView> view = FrameView::External;
  std::string size = "800x600";
  bool movie = false;
  double fps = 10;
  std::string cmap;
  param::Choice<FrameRange> range = FrameRange::First;
  std::optional<double> range_min, range_max;
  param::Choice<FrameCamera> camera = FrameCamera::First;
  double zoom = 1;
};

const param::Table<RunParams>& run_table();
const param::Table<TissueParams>& tissue_table();
const param::Table<topo::DivisionParams>& division_table();  // [division] v_th
const param::Table<ReconnectionParams>& reconnection_table();
const param::Table<OutputParams>& output_table();
const param::Table<FramesParams>& frames_table();

}  // namespace tv::scene
