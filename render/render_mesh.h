// The plain render mesh: what render/ draws. Built from a tissue by src/render_extract.h
// (render/ never sees the cell network). Shapes: #T triangles, #S edge segments.
#pragma once
#include <Eigen/Core>
#include <vector>

namespace tv::render {

struct RenderMesh {
  std::vector<float> tri_xyz;     // 9 * #T: the three corners of each triangle
  std::vector<float> tri_normal;  // 3 * #T: shading normal (the face's outward unit normal)
  std::vector<double> tri_value;  // #T: the scalar coloured on this triangle (NaN: no value, grey)
  std::vector<float> edge_xyz;    // 6 * #S: the two ends of each outline segment

  // Framing: the sphere automatic framing fits in view (radius <= 0: taken from the triangles),
  // and the points the view is cropped to (3 * #P, e.g. every tissue vertex; empty: the triangles),
  // so that the external and internal views of one tissue are framed alike.
  Eigen::Vector3d frame_centre = Eigen::Vector3d::Zero();
  double frame_radius = 0.0;
  std::vector<float> frame_xyz;

  std::size_t num_triangles() const { return tri_value.size(); }
  std::size_t num_edges() const { return edge_xyz.size() / 6; }
  bool empty() const { return tri_value.empty(); }
};

}  // namespace tv::render
