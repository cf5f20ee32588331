#include "src/mechanics/energy.h"

#include <cmath>

#include "geometry/geometry_cache.h"
#include "src/mechanics/parallel.h"

namespace tv::mech {

void GeometryAdjoint::reset(const Compiled& c) {
  d_cell_volume.setZero(c.num_cells);
  d_cell_area.setZero(c.num_cells);
  nf_ = c.num_faces;
  nv_ = c.num_vertices;
  uses_face_terms = false;
  uses_vertex_terms = false;
}

namespace {

// What the forward pass computes per face corner k (the edge k -> k+1 of a face loop, in
// face_vtx order) that the backward pass needs again: the edge length l_k, the unit normal of
// the fan triangle (c, r_k, r_k+1) (zero where that triangle is degenerate), and per face the
// perimeter L = sum_k l_k (the face centre's own sums, in its order: the backward pass gets the
// same numbers it used to recompute, bit for bit).
struct CornerGeometry {
  Eigen::VectorXd edge_length;  // face_vtx.size()
  Eigen::Matrix3Xd fan_normal;  // 3 x face_vtx.size()
  Eigen::VectorXd perimeter;    // #F
  void resize(const Compiled& c) {
    const Eigen::Index nk = static_cast<Eigen::Index>(c.face_vtx.size());
    if (edge_length.size() != nk) {
      edge_length.resize(nk);
      fan_normal.resize(3, nk);
    }
    if (perimeter.size() != c.num_faces) perimeter.resize(c.num_faces);
  }
};

inline Vec3 unit_or_zero(const Vec3& v, double norm) { return norm > 0 ? Vec3(v / norm) : Vec3::Zero(); }

// One face's vertex positions, gathered once from X into contiguous scratch (a chunk of a
// parallel pass owns one): the face passes read each corner's position two to four times, and
// X is read in face order, i.e. scattered. Copies only: the arithmetic is unchanged.
struct FaceScratch {
  std::vector<Vec3> r, out;
  const Vec3* gather(const Positions& X, const int* loop, int n) {
    if (static_cast<int>(r.size()) < n) {
      r.resize(static_cast<std::size_t>(n));
      out.resize(static_cast<std::size_t>(n));
    }
    for (int k = 0; k < n; ++k) r[k] = X.col(loop[k]);
    return r.data();
  }
};

// The forward pass (compute_mechanics_geometry), with the corner quantities when `corners`.
void forward_pass(const Compiled& c, const Positions& X, Geometry& g, int threads, CornerGeometry* corners) {
  const int nf = c.num_faces, nc = c.num_cells;
  g.resize(nf, nc);
  const int* fv = c.face_vtx.data();
  const int* fp = c.face_ptr.data();
  if (corners) corners->resize(c);
  parallel_range(nf, threads, [&](int f0, int f1) {
    FaceScratch scratch;
    for (int f = f0; f < f1; ++f) {
      const int b = fp[f], n = fp[f + 1] - b;
      const Vec3* r = scratch.gather(X, fv + b, n);
      double* len = corners ? corners->edge_length.data() + b : nullptr;
      const Vec3 rc = length_weighted_centre(
          n, [&](int k) { return r[k]; }, len, corners ? &corners->perimeter[f] : nullptr);
      Vec3 vec = Vec3::Zero(), rr = Vec3::Zero();
      double area = 0;
      for (int k = 0; k < n; ++k) {
        const Vec3& ra = r[k];
        const Vec3& rb = r[k + 1 == n ? 0 : k + 1];
        const Vec3 cr = (ra - rc).cross(rb - rc);
        const double crn = cr.norm();
        vec += cr;
        area += crn;
        rr += ra.cross(rb);
        if (corners) corners->fan_normal.col(b + k) = unit_or_zero(cr, crn);
      }
      g.face_centre.col(f) = rc;
      g.face_vector.col(f) = 0.5 * vec;
      g.face_area[f] = 0.5 * area;
      g.face_volume[f] = rc.dot(rr) / 6.0;
    }
  });
  parallel_range(nc, threads, [&](int j0, int j1) {
    for (int j = j0; j < j1; ++j) {
      double v = 0, s = 0;
      for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
        const int f = c.cell_face[p];
        v += c.cell_face_sign[p] * g.face_volume[f];
        s += g.face_area[f];
      }
      g.cell_volume[j] = v;
      g.cell_area[j] = s;
    }
  });
}

// Gradient of a*A_f + b*V_f with respect to the face's vertices, written to out[0..n).
// A_f = sum_k |(r_k - c) x (r_k+1 - c)| / 2, V_f = sum_k c.(r_k x r_k+1) / 6, and
// c = sum_k l_k m_k / L (length-weighted edge midpoints): the explicit dependence on the
// vertices is taken first, then dU/dc is pushed back through c (through the midpoints
// and through the edge lengths, dl_k = e_k.(dr_k+1 - dr_k)). The edge lengths l_k, their sum L
// and the unit fan normals n_k (used only when a != 0) are the forward pass's own numbers
// (CornerGeometry), so no square root or normal is computed again here.
// r: the face's vertex positions (FaceScratch); out: n contiguous slots, overwritten.
template <class Normal>
inline void face_corner_gradient(const Vec3* r, int n, const Vec3& c, double a, double b, const double* len,
                                 double L, Normal&& normal, Vec3* out) {
  for (int k = 0; k < n; ++k) out[k].setZero();
  Vec3 gc = Vec3::Zero();
  const double b6 = b / 6.0, a2 = 0.5 * a;
  for (int k = 0; k < n; ++k) {
    const int k1 = k + 1 == n ? 0 : k + 1;
    const Vec3& rk = r[k];
    const Vec3& rk1 = r[k1];
    if (b != 0) {
      // c.(rk x rk1): d/drk = rk1 x c, d/drk1 = c x rk, d/dc = rk x rk1
      out[k] += b6 * rk1.cross(c);
      out[k1] += b6 * c.cross(rk);
      gc += b6 * rk.cross(rk1);
    }
    if (a != 0) {
      const Vec3 nh = normal(k);  // zero for a degenerate fan triangle: no contribution
      const Vec3 p = rk - c, q = rk1 - c;
      const Vec3 dp = a2 * q.cross(nh), dq = a2 * nh.cross(p);
      out[k] += dp;
      out[k1] += dq;
      gc -= dp + dq;
    }
  }
  // Push dU/dc back to the vertices.
  if (L > 0) {
    const double invL = 1.0 / L;
    for (int k = 0; k < n; ++k) {
      const int k1 = k + 1 == n ? 0 : k + 1;
      const Vec3& rk = r[k];
      const Vec3& rk1 = r[k1];
      const Vec3 d = rk1 - rk;
      const double l = len[k];
      const Vec3 mid_part = (0.5 * l * invL) * gc;
      out[k] += mid_part;
      out[k1] += mid_part;
      if (l > 0) {
        const double alpha = gc.dot(0.5 * (rk + rk1) - c) * invL / l;  // (gc.(m_k - c)/L) / l_k
        out[k1] += alpha * d;
        out[k] -= alpha * d;
      }
    }
  } else {
    for (int k = 0; k < n; ++k) out[k] += gc / n;
  }
}

// backpropagate() with the forward pass's corner quantities at the same X.
void backpropagate_with(const Compiled& c, const Positions& X, const Geometry& g, const CornerGeometry& cg,
                        const GeometryAdjoint& adj, const CornerMap& corners, Eigen::Matrix3Xd& corner,
                        Eigen::Matrix3Xd& G, int threads) {
  const int nf = c.num_faces, nv = c.num_vertices;
  corner.resize(3, static_cast<Eigen::Index>(c.face_vtx.size()));
  const int* fv = c.face_vtx.data();
  parallel_range(nf, threads, [&](int f0, int f1) {
    FaceScratch scratch;
    for (int f = f0; f < f1; ++f) {
      const int c0 = c.face_cell0[f], c1 = c.face_cell1[f];
      // The loop is outward for cell0 (its volume gets +V_f) and inward for cell1 (-V_f).
      double a = adj.d_cell_area[c0], b = adj.d_cell_volume[c0];
      if (c1 >= 0) {
        a += adj.d_cell_area[c1];
        b -= adj.d_cell_volume[c1];
      }
      if (adj.uses_face_terms) {
        a += adj.d_face_area[f];
        b += adj.d_face_volume[f];
      }
      const int beg = c.face_ptr[f], n = c.face_ptr[f + 1] - beg;
      const Vec3* r = scratch.gather(X, fv + beg, n);
      Vec3* out = scratch.out.data();
      face_corner_gradient(
          r, n, g.face_centre.col(f), a, b, cg.edge_length.data() + beg, cg.perimeter[f],
          [&](int k) { return Vec3(cg.fan_normal.col(beg + k)); }, out);
      for (int k = 0; k < n; ++k) corner.col(beg + k) = out[k];
    }
  });
  G.resize(3, nv);
  parallel_range(nv, threads, [&](int v0, int v1) {
    for (int v = v0; v < v1; ++v) {
      Vec3 s = Vec3::Zero();
      for (int p = corners.ptr[v]; p < corners.ptr[v + 1]; ++p) s += corner.col(corners.idx[p]);
      if (adj.uses_vertex_terms) s += adj.d_X.col(v);
      G.col(v) = s;
    }
  });
}

}  // namespace

void compute_mechanics_geometry(const Compiled& c, const Positions& X, Geometry& g, int threads) {
  forward_pass(c, X, g, threads, nullptr);
}

void CornerMap::build(const Compiled& c) {
  const int nv = c.num_vertices;
  ptr.assign(nv + 1, 0);
  for (int v : c.face_vtx) ++ptr[v + 1];
  for (int v = 0; v < nv; ++v) ptr[v + 1] += ptr[v];
  idx.resize(c.face_vtx.size());
  std::vector<int> fill(ptr.begin(), ptr.end() - 1);
  for (int k = 0; k < static_cast<int>(c.face_vtx.size()); ++k) idx[fill[c.face_vtx[k]]++] = k;
}

void backpropagate(const Compiled& c, const Positions& X, const Geometry& g, const GeometryAdjoint& adj,
                   const CornerMap& corners, Eigen::Matrix3Xd& corner, Eigen::Matrix3Xd& G, int threads) {
  // the corner quantities from g's face centres (EnergyModel takes them from its forward pass)
  CornerGeometry cg;
  cg.resize(c);
  const int* fv = c.face_vtx.data();
  parallel_range(c.num_faces, threads, [&](int f0, int f1) {
    for (int f = f0; f < f1; ++f) {
      const int b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
      length_weighted_centre(n, [&](int k) { return Vec3(X.col(fv[b + k])); }, cg.edge_length.data() + b,
                             &cg.perimeter[f]);
      const Vec3 rc = g.face_centre.col(f);
      for (int k = 0; k < n; ++k) {
        const Vec3 cr = (X.col(fv[b + k]) - rc).cross(X.col(fv[b + (k + 1 == n ? 0 : k + 1)]) - rc);
        cg.fan_normal.col(b + k) = unit_or_zero(cr, cr.norm());
      }
    }
  });
  backpropagate_with(c, X, g, cg, adj, corners, corner, G, threads);
}

void cell_volume_gradients(const Compiled& c, const Positions& X, const Geometry& g, Eigen::Matrix3Xd& out) {
  out.setZero(3, static_cast<Eigen::Index>(c.cellv_idx.size()));
  std::vector<int> slot(c.num_vertices, -1);
  FaceScratch scratch;
  std::vector<double> len;
  for (int j = 0; j < c.num_cells; ++j) {
    const int vb = c.cellv_ptr[j], ve = c.cellv_ptr[j + 1];
    for (int p = vb; p < ve; ++p) slot[c.cellv_idx[p]] = p;
    for (int q = c.cell_ptr[j]; q < c.cell_ptr[j + 1]; ++q) {
      const int f = c.cell_face[q];
      const int beg = c.face_ptr[f], n = c.face_ptr[f + 1] - beg;
      // the volume only (a = 0): no fan normals; the lengths as the face centre takes them
      const Vec3* r = scratch.gather(X, c.face_vtx.data() + beg, n);
      len.resize(n);
      double L = 0;
      length_weighted_centre(n, [&](int k) { return r[k]; }, len.data(), &L);
      face_corner_gradient(
          r, n, g.face_centre.col(f), 0.0, static_cast<double>(c.cell_face_sign[q]), len.data(), L,
          [](int) { return Vec3::Zero(); }, scratch.out.data());
      for (int k = 0; k < n; ++k) out.col(slot[c.face_vtx[beg + k]]) += scratch.out[k];
    }
    for (int p = vb; p < ve; ++p) slot[c.cellv_idx[p]] = -1;
  }
}

double VolumeElasticity::energy(const TermContext& ctx) const {
  double e = 0;
  for (int j = 0; j < ctx.c.num_cells; ++j) {
    const double r = ctx.g.cell_volume[j] / ctx.v_eq[j] - 1.0;
    e += 0.5 * kv_ * r * r;
  }
  return e;
}

double VolumeElasticity::accumulate(const TermContext& ctx, GeometryAdjoint& adj) const {
  double e = 0;
  for (int j = 0; j < ctx.c.num_cells; ++j) {
    const double v0 = ctx.v_eq[j];
    const double r = ctx.g.cell_volume[j] / v0 - 1.0;
    e += 0.5 * kv_ * r * r;
    adj.d_cell_volume[j] += kv_ * r / v0;
  }
  return e;
}

bool VolumeElasticity::volume_stiffness(const TermContext& ctx, Eigen::VectorXd& w) const {
  for (int j = 0; j < ctx.c.num_cells; ++j) w[j] += kv_ / (ctx.v_eq[j] * ctx.v_eq[j]);
  return true;
}

double SurfaceTension::energy(const TermContext& ctx) const {
  return kappa_s_ * ctx.g.cell_area.sum();
}

double SurfaceTension::accumulate(const TermContext& ctx, GeometryAdjoint& adj) const {
  adj.d_cell_area.array() += kappa_s_;
  return kappa_s_ * ctx.g.cell_area.sum();
}

void EnergyModel::topology_changed(const Compiled& c) {
  corners_.build(c);
  corners_for_nnz_ = static_cast<int>(c.face_vtx.size());
  corners_for_nv_ = c.num_vertices;
}

void EnergyModel::note_pass(const Geometry& g, const Compiled& c, const Positions& X) const {
  pass_g_ = &g;
  copy_columns(pass_X_, X, threads_);
  pass_nf_ = c.num_faces;
  pass_nc_ = c.num_cells;
  pass_nfv_ = c.face_vtx.size();
}

bool EnergyModel::geometry_is_of(const Geometry& g, const Compiled& c, const Positions& X) const {
  return pass_g_ == &g && pass_nf_ == c.num_faces && pass_nc_ == c.num_cells && pass_nfv_ == c.face_vtx.size() &&
         same_bits_columns(pass_X_, X, threads_);
}

double EnergyModel::energy(const Compiled& c, const Positions& X, const std::vector<double>& v_eq,
                           Geometry& g) const {
  compute_mechanics_geometry(c, X, g, threads_);
  note_pass(g, c, X);
  const TermContext ctx{c, X, g, v_eq};
  double e = 0;
  for (const auto& t : terms_) e += t->energy(ctx);
  return e;
}

double EnergyModel::energy_and_gradient(const Compiled& c, const Positions& X, const std::vector<double>& v_eq,
                                        Geometry& g, Eigen::Matrix3Xd& grad) {
  if (corners_for_nnz_ != static_cast<int>(c.face_vtx.size()) || corners_for_nv_ != c.num_vertices)
    topology_changed(c);
  // the forward pass's corner quantities, consumed by the backward pass of this same call
  thread_local CornerGeometry cg;
  forward_pass(c, X, g, threads_, &cg);
  note_pass(g, c, X);
  adj_.reset(c);
  const TermContext ctx{c, X, g, v_eq};
  double e = 0;
  for (const auto& t : terms_) e += t->accumulate(ctx, adj_);
  backpropagate_with(c, X, g, cg, adj_, corners_, corner_scratch_, grad, threads_);
  return e;
}

bool EnergyModel::volume_stiffness(const Compiled& c, const Positions& X, const std::vector<double>& v_eq,
                                   const Geometry& g, Eigen::VectorXd& w) const {
  w.setZero(c.num_cells);
  const TermContext ctx{c, X, g, v_eq};
  bool any = false;
  for (const auto& t : terms_) any = t->volume_stiffness(ctx, w) || any;
  return any;
}

}  // namespace tv::mech
