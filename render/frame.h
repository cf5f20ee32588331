// What a frame looks like: size, camera, colour scale, view, overlays. Plain data shared by
// the renderer (render/) and the mesh extraction (src/render_extract.h).
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>

#include "render/colormap.h"

namespace tv::render {

enum class Projection { Perspective, Orthographic };

struct CameraOptions {
  // Direction from the target towards the camera (any length); ignored when `position` is set.
  Eigen::Vector3d direction{0.55, -0.9, 0.75};
  Eigen::Vector3d up{0.0, 0.0, 1.0};
  std::optional<Eigen::Vector3d> target;    // default: the framing sphere's centre
  std::optional<Eigen::Vector3d> position;  // default: on `direction`, far enough to frame
  double zoom = 1.0;                        // > 1 magnifies
  Projection projection = Projection::Perspective;
  double fov_deg = 30.0;                    // perspective: full angle across the smaller side
  // Without an explicit target or position: after framing the sphere, crop the view to the
  // tissue's projected extent (a flat sheet seen obliquely fills the frame instead of a band).
  bool auto_fit = true;
};

struct CameraMatrices {
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();  // world -> camera (camera looks down -z)
  Eigen::Matrix4d proj = Eigen::Matrix4d::Identity();  // camera -> clip
  Eigen::Vector3d eye = Eigen::Vector3d::Zero();
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  bool orthographic = false;
};

enum class View { External, Internal };

// Internal view: cells whose centroid lies on the positive side of the plane,
// normal . (c - point) > 0, are cut away. Unset parts default to the framing centre and
// the direction towards the camera (so the near half is removed).
struct ClipPlane {
  std::optional<Eigen::Vector3d> point;
  std::optional<Eigen::Vector3d> normal;
};

struct FrameOptions {
  int width = 1600, height = 1200;
  CameraOptions camera;
  // When set, these matrices are used as they are instead of framing the mesh (`camera` is then
  // ignored): the frames of a run share the first frame's camera, so a movie neither zooms nor
  // pans (src/run/frames.h). They belong to this width and height.
  std::optional<CameraMatrices> fixed_camera;
  ColorScale scale;
  View view = View::External;
  ClipPlane clip;

  RGB background{1.0f, 1.0f, 1.0f};
  bool edges = true;
  RGB edge_colour{0.15f, 0.15f, 0.15f};
  double edge_width = 1.5;  // in pixels of a 1200-pixel-high image; scales with the height
  int msaa_samples = 4;     // clamped to GL_MAX_SAMPLES
  bool cull_back_faces = true;  // safe: drawn faces bound closed outward surfaces
  int supersample = 1;      // > 1: renders s x larger, then box-filters down (costly on llvmpipe)

  bool colorbar = true;
  std::string colorbar_label;         // e.g. "activator A"
  std::optional<double> time;         // draws "t = ..." at the top left
  std::string title;                  // optional text at the top left (above the time)
};

}  // namespace tv::render
