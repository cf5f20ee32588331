#include "geometry/geometry_cache.h"

namespace tv {

namespace {
constexpr std::array<unsigned, 3> kBits = {kFaceGeometry, kCellGeometry, kCellCentroids};
}

void GeometryCache::require(unsigned what) {
  for (std::size_t i = 0; i < kBits.size(); ++i)
    if (what & kBits[i]) ++count_[i];
}

void GeometryCache::unrequire(unsigned what) {
  for (std::size_t i = 0; i < kBits.size(); ++i)
    if ((what & kBits[i]) && count_[i] > 0) --count_[i];  // saturating: a destructor may call it
}

unsigned GeometryCache::required() const {
  unsigned r = 0;
  for (std::size_t i = 0; i < kBits.size(); ++i)
    if (count_[i] > 0) r |= kBits[i];
  return geometry_closure(r);
}

bool GeometryCache::same_state(const Compiled& c, std::uint64_t topology_version, const Positions& X) const {
  return have_ != 0 && version_ == topology_version && faces_ == c.num_faces && cells_ == c.num_cells &&
         same_bits(X_, X);
}

bool GeometryCache::current(const Compiled& c, std::uint64_t topology_version, const Positions& X,
                            unsigned what) const {
  const unsigned need = geometry_closure(what) | required();
  return (have_ & need) == need && same_state(c, topology_version, X);
}

void GeometryCache::stamp(const Compiled& c, std::uint64_t topology_version, const Positions& X, unsigned have) {
  have_ = have;
  version_ = topology_version;
  faces_ = c.num_faces;
  cells_ = c.num_cells;
  X_ = X;
}

const Geometry& GeometryCache::get(const Compiled& c, std::uint64_t topology_version, const Positions& X,
                                   unsigned what) {
  const unsigned need = geometry_closure(what) | required();
  const bool same = same_state(c, topology_version, X);
  if (same && (have_ & need) == need) return g_;
  // one pass for everything needed now (and what the stored geometry had, if still current)
  const unsigned pass = need | (same ? have_ : 0u);
  compute_geometry(c, X, g_, pass);
  stamp(c, topology_version, X, pass);
  ++passes_;
  return g_;
}

void GeometryCache::adopt(const Compiled& c, std::uint64_t topology_version, const Positions& X,
                          const Geometry& g, unsigned what) {
  what = geometry_closure(what) & (kFaceGeometry | kCellGeometry);  // g has no centroids to give
  if (!what || (same_state(c, topology_version, X) && (have_ & what) == what)) return;
  g_.resize(c.num_faces, c.num_cells);
  g_.face_centre = g.face_centre;
  g_.face_vector = g.face_vector;
  g_.face_area = g.face_area;
  g_.face_volume = g.face_volume;
  if (what & kCellGeometry) {
    g_.cell_volume = g.cell_volume;
    g_.cell_area = g.cell_area;
  }
  stamp(c, topology_version, X, what);
  ++adopted_;
}

void GeometryCache::adopt_by_swap(const Compiled& c, std::uint64_t topology_version, Positions& X_at, Geometry& g,
                                  unsigned what) {
  what = geometry_closure(what) & (kFaceGeometry | kCellGeometry);
  if (!what) return;
  g_.face_centre.swap(g.face_centre);
  g_.face_vector.swap(g.face_vector);
  g_.face_area.swap(g.face_area);
  g_.face_volume.swap(g.face_volume);
  if (what & kCellGeometry) {
    g_.cell_volume.swap(g.cell_volume);
    g_.cell_area.swap(g.cell_area);
  }
  g_.resize(c.num_faces, c.num_cells);  // the arrays not taken (their values are not claimed below)
  have_ = what;
  version_ = topology_version;
  faces_ = c.num_faces;
  cells_ = c.num_cells;
  X_.swap(X_at);
  ++adopted_;
}

}  // namespace tv
