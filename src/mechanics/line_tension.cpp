// Line tension: U = Lambda sum_e l_e over every unique edge of the network, an edge energy the
// paper's model does not have (docs/model.md §3: volume and surface terms only) and a scene may
// add (docs/mechanics.md "Energy terms"). Its force pulls each edge's two vertices together
// along the edge. Scene key mechanics.line_tension (Lambda >= 0, energy per length; 0, the
// default, leaves the term out).
#include <memory>

#include "src/mechanics/energy_terms.h"

namespace tv::mech {
namespace {

class LineTension final : public EnergyTerm {
 public:
  explicit LineTension(double lambda) : lambda_(lambda) {}
  std::string name() const override { return "line_tension"; }
  double energy(const TermContext& ctx) const override {
    double e = 0;
    for (int k = 0; k < ctx.c.num_edges(); ++k)
      e += (ctx.X.col(ctx.c.edge_a[k]) - ctx.X.col(ctx.c.edge_b[k])).norm();
    return lambda_ * e;
  }
  // dU/dX directly: d l_e / d x_a = (x_a - x_b) / l_e, and the opposite for x_b.
  double accumulate(const TermContext& ctx, GeometryAdjoint& adj) const override {
    adj.use_vertex_terms();
    double e = 0;
    for (int k = 0; k < ctx.c.num_edges(); ++k) {
      const int a = ctx.c.edge_a[k], b = ctx.c.edge_b[k];
      const Eigen::Vector3d d = ctx.X.col(a) - ctx.X.col(b);
      const double l = d.norm();
      e += l;
      if (!(l > 0)) continue;  // a zero-length edge: a kink, no defined direction
      adj.d_X.col(a) += (lambda_ / l) * d;
      adj.d_X.col(b) -= (lambda_ / l) * d;
    }
    return lambda_ * e;
  }

 private:
  double lambda_;
};

}  // namespace

EnergyTermEntry term_line_tension() {
  return {"line_tension",
          {term_key("line_tension", 0.0, param::at_least(0), "E/L",
                    "line tension Lambda: U += Lambda x (sum of the edge lengths); 0 = off [E]")},
          [](const Params& p) -> std::unique_ptr<EnergyTerm> {
            const double lambda = term_param(p, "line_tension");
            if (lambda == 0) return nullptr;
            return std::make_unique<LineTension>(lambda);
          }};
}

}  // namespace tv::mech
