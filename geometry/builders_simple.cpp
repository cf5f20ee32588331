// Hand-made analytic tissues: blocks of cubes, prisms, a truncated octahedron.
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <map>

#include "geometry/builders.h"

namespace tv {

PolyTissue build_block(int nx, int ny, int nz) {
  PolyTissue t;
  auto vid = [&](int i, int j, int k) { return (k * (ny + 1) + j) * (nx + 1) + i; };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) t.points.emplace_back(i, j, k);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int a = vid(i, j, k), b = vid(i + 1, j, k), c = vid(i + 1, j + 1, k), d = vid(i, j + 1, k);
        const int e = vid(i, j, k + 1), f = vid(i + 1, j, k + 1), g = vid(i + 1, j + 1, k + 1), h = vid(i, j + 1, k + 1);
        // outward loops (counter-clockwise seen from outside)
        t.cells.push_back({{a, d, c, b}, {e, f, g, h}, {a, b, f, e}, {b, c, g, f}, {c, d, h, g}, {d, a, e, h}});
        const FaceKind bottom = (nz == 1) ? FaceKind::Basal : FaceKind::Lateral;
        const FaceKind top = (nz == 1) ? FaceKind::Apical : FaceKind::Lateral;
        t.kinds.push_back({bottom, top, FaceKind::Lateral, FaceKind::Lateral, FaceKind::Lateral, FaceKind::Lateral});
      }
  return t;
}

PolyTissue build_cube(double a) {
  PolyTissue t = build_block(1, 1, 1);
  for (auto& p : t.points) p *= a;
  return t;
}

PolyTissue build_prism(int sides, double radius, double height) {
  PolyTissue t;
  for (int z = 0; z < 2; ++z)
    for (int i = 0; i < sides; ++i) {
      const double th = 2 * M_PI * i / sides;
      t.points.emplace_back(radius * std::cos(th), radius * std::sin(th), z * height);
    }
  std::vector<std::vector<int>> faces;
  std::vector<int> bottom, top;
  for (int i = sides - 1; i >= 0; --i) bottom.push_back(i);
  for (int i = 0; i < sides; ++i) top.push_back(sides + i);
  faces.push_back(bottom);
  faces.push_back(top);
  for (int i = 0; i < sides; ++i) {
    const int j = (i + 1) % sides;
    faces.push_back({i, j, sides + j, sides + i});
  }
  t.cells.push_back(faces);
  std::vector<FaceKind> k(faces.size(), FaceKind::Lateral);
  k[0] = FaceKind::Basal;
  k[1] = FaceKind::Apical;
  t.kinds.push_back(k);
  return t;
}

PolyTissue build_truncated_octahedron(double a) {
  // Vertices: all permutations of (0, +-1, +-2) * a/sqrt(2); edge length a.
  PolyTissue t;
  const double s = a / std::sqrt(2.0);
  std::map<std::array<int, 3>, int> id;
  const std::array<std::array<int, 3>, 6> perms{{{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  for (const auto& pm : perms)
    for (int s1 : {-1, 1})
      for (int s2 : {-1, 1}) {
        std::array<int, 3> base{0, s1 * 1, s2 * 2};
        std::array<int, 3> v{};
        for (int i = 0; i < 3; ++i) v[pm[i]] = base[i];
        if (!id.count(v)) {
          id[v] = static_cast<int>(t.points.size());
          t.points.emplace_back(v[0] * s, v[1] * s, v[2] * s);
        }
      }
  // Faces: the planes n.x = const for n in {+-e_i} (squares, n.x = 2) and {+-1,+-1,+-1} (hexagons, n.x = 3),
  // vertices ordered by angle around n.
  std::vector<std::vector<int>> faces;
  auto make_face = [&](const Vec3& n, double level) {
    std::vector<std::pair<double, int>> vs;
    Vec3 u = n.unitOrthogonal(), w = n.normalized().cross(u);
    for (const auto& [k, i] : id) {
      const Vec3 p(k[0], k[1], k[2]);
      if (std::abs(p.dot(n) - level) < 1e-9) vs.emplace_back(std::atan2(p.dot(w), p.dot(u)), i);
    }
    std::sort(vs.begin(), vs.end());
    std::vector<int> l;
    for (auto& [ang, i] : vs) l.push_back(i);
    faces.push_back(l);
  };
  for (int i = 0; i < 3; ++i)
    for (int sg : {-1, 1}) {
      Vec3 n = Vec3::Zero();
      n[i] = sg;
      make_face(n, 2);
    }
  for (int a1 : {-1, 1})
    for (int a2 : {-1, 1})
      for (int a3 : {-1, 1}) make_face(Vec3(a1, a2, a3), 3);
  t.cells.push_back(faces);
  return t;
}

}  // namespace tv
