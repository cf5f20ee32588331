// Energy terms of the vertex model (docs/model.md §3, Eq 3) as composable objects, after tyssue's
// effectors: each term reads the geometry of the compiled form and adds its energy and its
// partial derivatives with respect to geometric quantities (cell volumes, cell areas, face
// areas, face volumes, or vertex positions directly) to an adjoint. One shared backward pass
// then turns the adjoint into the exact gradient with respect to vertex positions, through
// Okuda's length-weighted face centre. A model is a list of terms: a new term (lumen pressure,
// line tension, ...) is a new class, and no solver code changes.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "geometry/geometry.h"

namespace tv::mech {

// What a term may read. X: 3 x #V; g: face centres, face vectors, face areas, face volumes,
// cell volumes and cell areas filled (cell centroids are not computed on the mechanics path);
// v_eq: #C equilibrium volumes.
struct TermContext {
  const Compiled& c;
  const Positions& X;
  const Geometry& g;
  const std::vector<double>& v_eq;
};

// dU/d(quantity) for every geometric quantity a term may depend on. Sizes: #C, #C, #F, #F, 3 x #V.
struct GeometryAdjoint {
  Eigen::VectorXd d_cell_volume, d_cell_area, d_face_area, d_face_volume;
  Eigen::Matrix3Xd d_X;  // direct dependence on positions (edge terms); usually zero
  bool uses_face_terms = false;    // use_face_terms() was called since reset()
  bool uses_vertex_terms = false;  // use_vertex_terms() was called since reset()
  // Zeroes the cell adjoints; the face and vertex ones only when a term asks for them (a term
  // that writes d_face_area / d_face_volume calls use_face_terms() first, one that writes d_X
  // use_vertex_terms()): they are usually absent, and zeroing them in every evaluation was a
  // 1.4 MB memset per gradient at 8000 cells.
  void reset(const Compiled& c);
  void use_face_terms() {
    if (uses_face_terms) return;
    d_face_area.setZero(nf_);
    d_face_volume.setZero(nf_);
    uses_face_terms = true;
  }
  void use_vertex_terms() {
    if (uses_vertex_terms) return;
    d_X.setZero(3, nv_);
    uses_vertex_terms = true;
  }

 private:
  int nf_ = 0, nv_ = 0;
};

class EnergyTerm {
 public:
  virtual ~EnergyTerm() = default;
  virtual std::string name() const = 0;
  // Energy only.
  virtual double energy(const TermContext& ctx) const = 0;
  // Adds dU/d(quantity) to adj and returns the energy.
  virtual double accumulate(const TermContext& ctx, GeometryAdjoint& adj) const = 0;
  // Gauss-Newton part of the Hessian as cell-wise rank-one terms w_j * grad(v_j) grad(v_j)^T:
  // writes w_j (per cell, 0 if none) and returns true when the term has one. Used by the
  // linearly implicit integrator and the stability-limit estimate.
  virtual bool volume_stiffness(const TermContext&, Eigen::VectorXd&) const { return false; }
};

// Volume elasticity: sum_j (kv/2) (v_j / v_eq,j - 1)^2.
class VolumeElasticity final : public EnergyTerm {
 public:
  explicit VolumeElasticity(double kv) : kv_(kv) {}
  std::string name() const override { return "volume_elasticity"; }
  double energy(const TermContext& ctx) const override;
  double accumulate(const TermContext& ctx, GeometryAdjoint& adj) const override;
  bool volume_stiffness(const TermContext& ctx, Eigen::VectorXd& w) const override;
  double kv() const { return kv_; }

 private:
  double kv_;
};

// Surface energy: sum_j kappa_s s_j (a shared face counts once in each of its two cells).
class SurfaceTension final : public EnergyTerm {
 public:
  explicit SurfaceTension(double kappa_s) : kappa_s_(kappa_s) {}
  std::string name() const override { return "surface_tension"; }
  double energy(const TermContext& ctx) const override;
  double accumulate(const TermContext& ctx, GeometryAdjoint& adj) const override;

 private:
  double kappa_s_;
};

// The fused forward pass the mechanics needs: face centres (length-weighted), face vectors,
// face areas, face volumes, cell volumes, cell areas. Same conventions and values as
// tv::compute_geometry, without the centroids. Allocates only when sizes change.
void compute_mechanics_geometry(const Compiled& c, const Positions& X, Geometry& g, int threads = 1);

// Backward pass: adds to G (3 x #V) the gradient of sum_f (a_f A_f + b_f V_f) + sum_j (...)
// given the adjoint; cell adjoints are pushed to faces with the cell-face signs.
// `corner` is scratch of 3 x face_vtx.size(); `vertex_corners` the vertex -> corner CSR.
struct CornerMap {
  std::vector<int> ptr, idx;  // vertex v's corners: idx[ptr[v]..ptr[v+1])
  void build(const Compiled& c);
};
void backpropagate(const Compiled& c, const Positions& X, const Geometry& g, const GeometryAdjoint& adj,
                   const CornerMap& corners, Eigen::Matrix3Xd& corner_scratch, Eigen::Matrix3Xd& G,
                   int threads = 1);

// Gradient of every cell volume: for cell j, the 3 x n_j block over its distinct vertices
// (cellv order), stored column-wise in a 3 x cellv_idx.size() matrix.
void cell_volume_gradients(const Compiled& c, const Positions& X, const Geometry& g, Eigen::Matrix3Xd& out);

// A model: a list of terms, plus the scratch of the backward pass.
class EnergyModel {
 public:
  void add(std::unique_ptr<EnergyTerm> term) { terms_.push_back(std::move(term)); }
  const std::vector<std::unique_ptr<EnergyTerm>>& terms() const { return terms_; }
  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }
  int threads() const { return threads_; }

  // Energy at X (computes the geometry into g).
  double energy(const Compiled& c, const Positions& X, const std::vector<double>& v_eq, Geometry& g) const;
  // Energy and gradient dU/dX (3 x #V) at X; g is left holding the geometry at X.
  double energy_and_gradient(const Compiled& c, const Positions& X, const std::vector<double>& v_eq, Geometry& g,
                             Eigen::Matrix3Xd& grad);
  // Sum of the terms' Gauss-Newton volume weights (see EnergyTerm::volume_stiffness).
  bool volume_stiffness(const Compiled& c, const Positions& X, const std::vector<double>& v_eq, const Geometry& g,
                        Eigen::VectorXd& w) const;
  // Call after a topology change (rebuilds the vertex -> corner map).
  void topology_changed(const Compiled& c);
  // True when the last energy() or energy_and_gradient() filled g, at positions equal to X bit
  // for bit, on a topology of c's sizes: g then holds the geometry of (c, X) (what the geometry
  // cache may adopt, Mechanics::advance). Costs a copy of X per evaluation.
  bool geometry_is_of(const Geometry& g, const Compiled& c, const Positions& X) const;
  // Forgets the last pass (a caller that wrote into its geometry by other means).
  void forget_pass() const { pass_g_ = nullptr; }
  // forget_pass(), handing over the positions of the pass (exchanged with `out`: no copy).
  void take_pass_positions(Positions& out) const {
    pass_g_ = nullptr;
    pass_X_.swap(out);
  }

 private:
  void note_pass(const Geometry& g, const Compiled& c, const Positions& X) const;
  std::vector<std::unique_ptr<EnergyTerm>> terms_;
  int threads_ = 1;
  CornerMap corners_;
  int corners_for_nnz_ = -1, corners_for_nv_ = -1;
  GeometryAdjoint adj_;
  Eigen::Matrix3Xd corner_scratch_;
  mutable const Geometry* pass_g_ = nullptr;  // the last forward pass: into what, at what state
  mutable Positions pass_X_;
  mutable int pass_nf_ = -1, pass_nc_ = -1;
  mutable std::size_t pass_nfv_ = 0;
};

}  // namespace tv::mech
