// The geometry of a tissue's current state, computed at most once per state and shared by every
// module (after geometry-central's require/unrequire): a module that reads a quantity on every
// step requires it for as long as it does, so that the one pass computes it alongside the others;
// a one-off reader names what it needs when it asks. The cache is stale after any change of the
// positions (compared bit for bit with the positions it was computed at, so no writer has to
// remember to invalidate it) or of the topology (the tissue's topology_version).
#pragma once
#include <array>
#include <cstdint>
#include <cstring>

#include "geometry/geometry.h"

namespace tv {

// The same positions bit for bit (sizes and every double's bits; -0 and +0 differ, a NaN equals
// itself): the test of "the same state" for computed geometry.
inline bool same_bits(const Positions& a, const Positions& b) {
  return a.cols() == b.cols() &&
         (a.size() == 0 ||
          std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0);
}

class GeometryCache {
 public:
  // Counted per quantity: require(q) twice needs unrequire(q) twice (unrequire of a quantity
  // not required does nothing).
  void require(unsigned what);
  void unrequire(unsigned what);
  // The quantities required now (closed under dependencies).
  unsigned required() const;

  // The geometry of (c, X) holding at least `what` and every required quantity. Runs one pass
  // when the cache is stale or lacks one of them, otherwise returns the stored one. The reference
  // stays valid for the cache's lifetime; its values change with the next pass.
  const Geometry& get(const Compiled& c, std::uint64_t topology_version, const Positions& X,
                      unsigned what = kAllGeometry);
  // True when get(c, version, X, what) would not run a pass.
  bool current(const Compiled& c, std::uint64_t topology_version, const Positions& X,
               unsigned what = kAllGeometry) const;
  // Takes g, the geometry of (c, X) computed elsewhere with compute_geometry's values bit for
  // bit (the mechanics' forward pass: faces and cells, Mechanics::advance), as the stored one
  // for `what` (closed under dependencies); nothing when the cache already holds what for that
  // state. Copies what it takes, so g stays the caller's.
  void adopt(const Compiled& c, std::uint64_t topology_version, const Positions& X, const Geometry& g,
             unsigned what);
  // adopt() without copying: g's face arrays (and cell volumes and areas, for kCellGeometry) are
  // exchanged with the stored ones, so g is left holding stale values for the caller to
  // overwrite, and X_at, positions equal to X bit for bit that the caller owns (Mechanics::advance:
  // its energy model's copy from the pass), is exchanged with the stored ones (X_at is left with
  // the old stamp). Taken even when the cache already holds that state.
  void adopt_by_swap(const Compiled& c, std::uint64_t topology_version, Positions& X_at, Geometry& g,
                     unsigned what);
  // Adoptions that were taken (tests, bench).
  long adopted() const { return adopted_; }
  // Forgets the stored geometry (the next get() runs a pass).
  void invalidate() { have_ = 0; }
  // Passes run so far (for tests and the run's summary).
  long passes() const { return passes_; }

 private:
  bool same_state(const Compiled& c, std::uint64_t topology_version, const Positions& X) const;
  // g_ now holds `have` for (c, version, X).
  void stamp(const Compiled& c, std::uint64_t topology_version, const Positions& X, unsigned have);
  Geometry g_;
  unsigned have_ = 0;  // quantities g_ holds for the state below
  std::uint64_t version_ = 0;
  int faces_ = -1, cells_ = -1;
  Positions X_;
  std::array<int, 3> count_{};  // require counts of kFaceGeometry, kCellGeometry, kCellCentroids
  long passes_ = 0, adopted_ = 0;
};

}  // namespace tv
