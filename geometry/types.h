// Plain types shared by every room of turingvertex. No CGAL here.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace tv {

using Vec3 = Eigen::Vector3d;
using Positions = Eigen::Matrix3Xd;  // 3 x #V, one column per vertex: the one home of positions

// Where a face sits in a monolayer (the builder knows; imported tissues are Unknown).
enum class FaceKind : std::int8_t { Unknown = 0, Lateral = 1, Apical = 2, Basal = 3 };
const char* face_kind_name(FaceKind k);

// A tissue as plain polygon lists: what builders and importers produce and what the
// cell network is built from. Every face loop is oriented outward from its cell
// (counter-clockwise seen from outside); a face shared by two cells appears in both,
// with opposite winding.
struct PolyTissue {
  std::vector<Vec3> points;
  std::vector<std::vector<std::vector<int>>> cells;  // [cell][face] -> vertex loop
  std::vector<std::vector<FaceKind>> kinds;          // same shape as cells, or empty
  std::size_t num_cells() const { return cells.size(); }
};

// Input that cannot be read or parsed (exit code 2).
struct ReadError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Input understood but invalid: a bad mesh, a bad value (exit code 1).
struct InvalidInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Output that cannot be written (a run folder that cannot be created, a full disk): exit code 3.
// Not "unreadable input": the input was fine, the output side failed.
struct WriteError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// A simulation that cannot continue (blow-up, inverted cell): exit code 1.
struct SimulationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace tv
