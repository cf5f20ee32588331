#include "src/scene/sections.h"

namespace tv::scene {

using namespace param;

const Table<RunParams>& run_table() {
  using P = RunParams;
  static const Table<P> t = {
      real<P>("t_end", &P::t_end, at_least(0), "T", "end time (model units; 1 cycle = tau_cycle)"),
      integer<P>("seed", &P::seed, between(0, 9.2e18), "", "seed of every random draw"),
      text<P>("name", &P::name, "name of the run (default folder runs/<name>)"),
      real<P>("dt", &P::dt, positive(), "T", "coupling step: modules exchange state every dt"),
      real<P>("progress_every", &P::progress_every, at_least(0), "s",
              "seconds between plain progress lines when stderr is not a terminal (log file, nohup, SLURM)"),
      integer<P>(
          "threads", &P::threads, between(0, 1024), "",
          "threads for the geometry, gradient and friction passes (0 = all cores); results do not depend "
          "on it"),
      integer<P>("stop_cells", &P::stop_cells, between(0, 1e9), "",
                 "end the run (status ok, with an output) once the tissue has at least this many cells, "
                 "checked after every coupling step; 0 = off"),
  };
  return t;
}

const Table<TissueParams>& tissue_table() {
  using P = TissueParams;
  static const Table<P> t = {
      choice<P>("kind", &P::kind, "initial tissue"),
      integer<P>("cells", &P::cells, between(1, 1e7), "", "number of cells for builders"),
      text<P>("path", &P::path, "file for kind = mesh | checkpoint"),
      real<P>(
          "scale", &P::scale, positive(), "1",
          "multiplies every position of the initial tissue (a mesh in other units; not for checkpoints) [E]"),
      choice<P>("v_eq", &P::v_eq,
                "initial v_eq: one (= v_ref), volume (current), cycle (uniform on [v_th/2, v_th]), keep (a "
                "checkpoint's); auto = cycle with growth, else one (keep for restart = new)"),
      choice<P>(
          "restart", &P::restart,
          "kind = checkpoint: continue its run bit-identically, or start a new experiment on its tissue "
          "and concentrations (clock from 0)"),
      choice<P>("order", &P::order,
                "numbering of cells and vertices: spatial (along a space-filling curve: faster, on two "
                "threads much faster), input (the builder's seeds, the file's order), auto = spatial for "
                "builders, input for meshes; not for checkpoints"),
  };
  return t;
}

const Table<topo::DivisionParams>& division_table() {
  using P = topo::DivisionParams;
  static const Table<P> t = {
      real<P>("v_th", &P::v_th, positive(), "L^3", "division volume (4/3 v_ref) [P]"),
  };
  return t;
}

const Table<ReconnectionParams>& reconnection_table() {
  using P = ReconnectionParams;
  static const Table<P> t = {
      real<P>("dl_th", &P::dl_th, positive(), "L", "edge threshold dl_th [T]"),
      real<P>("interval", &P::interval, positive(), "T", "reconnection interval dt_r [T]"),
      real<P>("crossing", &P::crossing, between(0, 1), "1",
              "between passes, an edge falling below crossing x dl_th (or halving again) is reconnected at "
              "that mechanics step (0: off) [E]"),
      boolean<P>("log", &P::log,
                 "write topology_ops.csv: every I->H / H->I attempt with its time, place, edge length and "
                 "outcome (ok, deferred or the refusal reason)"),
  };
  return t;
}

const Table<OutputParams>& output_table() {
  using P = OutputParams;
  static const Table<P> t = {
      text<P>("dir", &P::dir, "run folder (default runs/<run.name>)"),
      real<P>("every", &P::every, positive(), "T", "output interval (model time)"),
      boolean<P>("cells", &P::cells, "write cells_NNNN.csv"),
      boolean<P>("adjacency", &P::adjacency, "write adjacency_NNNN.csv"),
      text<P>("species", &P::species,
              "species whose spots series.csv counts and output.frames.color = activator shows"),
      boolean<P>("vtu", &P::vtu, "write tissue_NNNN.vtu + tissue.pvd"),
      choice<P>("vtu_format", &P::vtu_format,
                "VTU arrays: zlib-compressed binary, appended (ParaView's default), or ASCII text"),
      boolean<P>("checkpoint", &P::checkpoint, "write checkpoint_NNNN.tvc"),
  };
  return t;
}

const Table<FramesParams>& frames_table() {
  using P = FramesParams;
  constexpr double inf = std::numeric_limits<double>::infinity();
  static const Table<P> t = {
      optional_real<P>("every", &P::every, positive(), "T", "frame interval (default output.every)"),
      text<P>("color", &P::color, "activator|inhibitor|curvature|id|<species>"),
      choice<P>("view", &P::view, "view"),
      text<P>("size", &P::size, "WxH pixels"),
      boolean<P>("movie", &P::movie, "assemble frames/movie.mp4 with ffmpeg"),
      real<P>("fps", &P::fps, between(1e-3, 1000), "1/s", "movie frames per second"),
      text<P>("cmap", &P::cmap,
              "colour map: white-red|viridis|cividis|magma|diverging|categorical (default: the field's own)"),
      choice<P>(
          "range", &P::range,
          "colour range: the first frame's, kept (first); range_min..range_max (fixed); every frame its "
          "own (auto)"),
      optional_real<P>("range_min", &P::range_min, between(-inf, inf), "",
                       "low end of the colour range (range = fixed)"),
      optional_real<P>("range_max", &P::range_max, between(-inf, inf), "",
                       "high end of the colour range (range = fixed)"),
      choice<P>(
          "camera", &P::camera,
          "the first frame's camera, kept (first), or every frame framed anew (auto: the view zooms as the "
          "tissue grows)"),
      real<P>("zoom", &P::zoom, between(1e-3, 1e3), "1", "camera magnification (< 1 leaves room for growth)"),
  };
  return t;
}

}  // namespace tv::scene
