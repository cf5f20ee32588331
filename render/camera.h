// Camera and frame layout: automatic framing of a sphere, view and projection matrices, and
// the projection of a world point to an image pixel (what tests use to find a cell).
#pragma once
#include <Eigen/Core>

#include "render/frame.h"
#include "render/render_mesh.h"

namespace tv::render {

// Where things go in the final image: the scene on the left, the colour bar on the right.
struct FrameLayout {
  int scene_width = 0;  // the scene viewport is x in [0, scene_width), full height
  int bar_x0 = 0, bar_x1 = 0, bar_y0 = 0, bar_y1 = 0;  // colour bar box (image pixels, y down)
  int text_px = 9;      // nominal text size (the em, in pixels): 2.4 % of the height, at least 9
  int text_pad = 4;     // margin of the labels from the image's edges
};
FrameLayout frame_layout(const FrameOptions& opt);

// The framing sphere of a mesh: its own if set (radius > 0), else the triangles' bounding sphere
// about the bounding-box centre.
void framing_sphere(const RenderMesh& mesh, Eigen::Vector3d& centre, double& radius);

// Matrices that frame the sphere (centre, radius) in a viewport of aspect width/height, then (with
// cam.auto_fit and no explicit target/position) crop to the projected extent of fit_xyz (3 * #P).
// Throws InvalidInput for a degenerate camera (zero direction, up parallel to the view, zoom <= 0).
CameraMatrices camera_matrices(const CameraOptions& cam, const Eigen::Vector3d& centre, double radius,
                               double aspect, const std::vector<float>* fit_xyz = nullptr);

// The camera of a frame of `mesh` (framing sphere, crop points, the scene viewport's aspect), or
// opt.fixed_camera when set.
CameraMatrices frame_camera(const FrameOptions& opt, const RenderMesh& mesh);

// Pixel coordinates of world point p in the final image of `opt` (x right, y down; pixel (i, j)
// covers [i, i+1) x [j, j+1)), for the framing of `mesh`.
Eigen::Vector2d project_to_pixel(const FrameOptions& opt, const RenderMesh& mesh, const Eigen::Vector3d& p);

// The unit vector from the target towards the camera (the default clip normal of the internal view).
Eigen::Vector3d towards_camera(const CameraOptions& cam, const Eigen::Vector3d& centre);

// Soft lighting, the same numbers the shader gets: colour * (ambient + diffuse * max(n.L, 0)), with
// n the camera-space unit normal turned towards the viewer and L a fixed key light in camera space.
struct Lighting {
  static constexpr double ambient = 0.68;
  static constexpr double diffuse = 0.32;
  static Eigen::Vector3d light_dir() { return Eigen::Vector3d(-0.35, 0.45, 1.0).normalized(); }
  // Factor for a camera-space normal n (need not face the viewer); `to_eye` is the unit
  // camera-space direction to the eye ((0,0,1) in orthographic views).
  static double factor(Eigen::Vector3d n, const Eigen::Vector3d& to_eye);
};

}  // namespace tv::render
