#include "render/camera.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "geometry/types.h"
#include "render/font.h"

namespace tv::render {

FrameLayout frame_layout(const FrameOptions& opt) {
  FrameLayout L;
  L.text_px = std::max(9, static_cast<int>(std::lround(opt.height * 0.024)));
  L.text_pad = std::max(3, static_cast<int>(std::lround(0.4 * L.text_px)));
  if (!opt.colorbar || opt.scale.kind == ColorMapKind::Categorical) {
    L.scene_width = opt.width;
    return L;
  }
  // The bar needs room for its tick labels beside it: the widest number format_number writes
  // ("-8.88e-88"), whatever the range, so that the scene's viewport (and with it a fixed camera)
  // does not change from frame to frame.
  const int bar_w = std::max(6, opt.width / 40);
  const int room = bar_w + text_width("-8.88e-88", L.text_px) + L.text_px / 2 + opt.width / 30;
  L.scene_width = std::max(1, opt.width - room);
  L.bar_x0 = L.scene_width;
  L.bar_x1 = L.bar_x0 + bar_w;
  L.bar_y0 = opt.height / 5;
  L.bar_y1 = opt.height - opt.height / 6;
  return L;
}

void framing_sphere(const RenderMesh& mesh, Eigen::Vector3d& centre, double& radius) {
  if (mesh.frame_radius > 0) {
    centre = mesh.frame_centre;
    radius = mesh.frame_radius;
    return;
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  const std::size_t n = mesh.tri_xyz.size() / 3;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p(mesh.tri_xyz[3 * i], mesh.tri_xyz[3 * i + 1], mesh.tri_xyz[3 * i + 2]);
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  if (n == 0) {
    centre.setZero();
    radius = 1.0;
    return;
  }
  centre = 0.5 * (lo + hi);
  radius = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p(mesh.tri_xyz[3 * i], mesh.tri_xyz[3 * i + 1], mesh.tri_xyz[3 * i + 2]);
    radius = std::max(radius, (p - centre).norm());
  }
  if (!(radius > 0)) radius = 1.0;
}

Eigen::Vector3d towards_camera(const CameraOptions& cam, const Eigen::Vector3d& centre) {
  const Eigen::Vector3d target = cam.target.value_or(centre);
  const Eigen::Vector3d d = cam.position ? Eigen::Vector3d(*cam.position - target) : cam.direction;
  if (!(d.norm() > 0) || !d.allFinite())
    throw InvalidInput("camera: the view direction is zero (camera position equals the target)");
  return d.normalized();
}

// Crop in normalised device coordinates: scale and shift x, y so the points' extent fills the
// view less a 4% margin on each side. Affine in NDC, so in clip space x' = s x - s cx w.
namespace {
void crop_to_points(CameraMatrices& M, const std::vector<float>& xyz, double zoom) {
  const Eigen::Matrix4d PV = M.proj * M.view;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const Eigen::Vector4d q = PV * Eigen::Vector4d(xyz[i], xyz[i + 1], xyz[i + 2], 1.0);
    if (!(q.w() > 0)) continue;
    const double x = q.x() / q.w(), y = q.y() / q.w();
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  if (x1 > x0 || y1 > y0) {
    const double ex = std::max(x1 - x0, 1e-12), ey = std::max(y1 - y0, 1e-12);
    // (the crop fills the view, so zoom applies after it: zoom < 1 leaves a margin, > 1 magnifies)
    const double s = std::min(2.0 / ex, 2.0 / ey) / 1.08 * zoom;
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    Eigen::Matrix4d C = Eigen::Matrix4d::Identity();
    C(0, 0) = s, C(1, 1) = s, C(0, 3) = -s * cx, C(1, 3) = -s * cy;
    M.proj = C * M.proj;
  }
}
}  // namespace

CameraMatrices camera_matrices(const CameraOptions& cam, const Eigen::Vector3d& centre, double radius,
                               double aspect, const std::vector<float>* fit_xyz) {
  if (!(cam.zoom > 0) || !std::isfinite(cam.zoom)) throw InvalidInput("camera: zoom must be > 0");
  if (cam.projection == Projection::Perspective && !(cam.fov_deg > 0 && cam.fov_deg < 170))
    throw InvalidInput("camera: field of view must be in (0, 170) degrees");
  CameraMatrices M;
  M.orthographic = cam.projection == Projection::Orthographic;
  M.target = cam.target.value_or(centre);
  const Eigen::Vector3d back = towards_camera(cam, centre);  // camera +z
  Eigen::Vector3d right = cam.up.cross(back);
  if (!(right.norm() > 1e-9 * std::max(1.0, cam.up.norm())))
    throw InvalidInput("camera: the up vector is parallel to the view direction");
  right.normalize();
  const Eigen::Vector3d up = back.cross(right);

  // Half-extent of the view across the smaller side: the sphere plus a small margin.
  const double margin = 1.04;
  const double half_min = radius * margin / cam.zoom;
  double distance;
  const double tan_half = std::tan(0.5 * cam.fov_deg * M_PI / 180.0);
  if (cam.position) {
    distance = (*cam.position - M.target).norm();
  } else if (M.orthographic) {
    distance = 3.0 * radius + (M.target - centre).norm();
  } else {
    // The sphere subtends the (unzoomed) field of view; zoom narrows the view, not the distance.
    distance = radius * margin / std::sin(0.5 * cam.fov_deg * M_PI / 180.0) + (M.target - centre).norm();
  }
  M.eye = M.target + distance * back;

  M.view.setIdentity();
  M.view.block<1, 3>(0, 0) = right.transpose();
  M.view.block<1, 3>(1, 0) = up.transpose();
  M.view.block<1, 3>(2, 0) = back.transpose();
  M.view(0, 3) = -right.dot(M.eye);
  M.view(1, 3) = -up.dot(M.eye);
  M.view(2, 3) = -back.dot(M.eye);

  // Depth range: everything within the sphere (about the framing centre) must fit.
  const double centre_depth = (M.eye - centre).dot(back);
  const double far_d = centre_depth + 1.5 * radius;
  const double near_d = std::max(centre_depth - 1.5 * radius, 1e-3 * far_d);
  M.proj.setZero();
  const double sx = aspect >= 1 ? aspect : 1.0, sy = aspect >= 1 ? 1.0 : 1.0 / aspect;
  if (M.orthographic) {
    const double hw = half_min * sx, hh = half_min * sy;
    M.proj(0, 0) = 1.0 / hw;
    M.proj(1, 1) = 1.0 / hh;
    M.proj(2, 2) = -2.0 / (far_d - near_d);
    M.proj(2, 3) = -(far_d + near_d) / (far_d - near_d);
    M.proj(3, 3) = 1.0;
  } else {
    const double t = tan_half / cam.zoom;
    M.proj(0, 0) = 1.0 / (t * sx);
    M.proj(1, 1) = 1.0 / (t * sy);
    M.proj(2, 2) = -(far_d + near_d) / (far_d - near_d);
    M.proj(2, 3) = -2.0 * far_d * near_d / (far_d - near_d);
    M.proj(3, 2) = -1.0;
  }
  if (cam.auto_fit && !cam.target && !cam.position && fit_xyz && fit_xyz->size() >= 3)
    crop_to_points(M, *fit_xyz, cam.zoom);
  return M;
}

CameraMatrices frame_camera(const FrameOptions& opt, const RenderMesh& mesh) {
  if (opt.fixed_camera) return *opt.fixed_camera;
  const FrameLayout L = frame_layout(opt);
  Eigen::Vector3d c;
  double r;
  framing_sphere(mesh, c, r);
  return camera_matrices(opt.camera, c, r, double(L.scene_width) / opt.height,
                         mesh.frame_xyz.empty() ? &mesh.tri_xyz : &mesh.frame_xyz);
}

Eigen::Vector2d project_to_pixel(const FrameOptions& opt, const RenderMesh& mesh, const Eigen::Vector3d& p) {
  const FrameLayout L = frame_layout(opt);
  const CameraMatrices M = frame_camera(opt, mesh);
  const Eigen::Vector4d clip = M.proj * M.view * p.homogeneous();
  const double nx = clip.x() / clip.w(), ny = clip.y() / clip.w();
  return {(nx + 1.0) * 0.5 * L.scene_width, (1.0 - ny) * 0.5 * opt.height};
}

double Lighting::factor(Eigen::Vector3d n, const Eigen::Vector3d& to_eye) {
  n.normalize();
  if (n.dot(to_eye) < 0) n = -n;
  return ambient + diffuse * std::max(n.dot(light_dir()), 0.0);
}

}  // namespace tv::render
