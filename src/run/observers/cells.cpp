// cells_NNNN.csv (output.cells): one row per cell, in cell order.
#include <sstream>

#include "geometry/io.h"
#include "src/run/observer.h"

namespace tv::run {
namespace {

class CellsObserver final : public Observer {
 public:
  explicit CellsObserver(std::string dir) : dir_(std::move(dir)) {}
  void write(const Output& o) override {
    const Compiled& c = o.T.topo;
    const CellState& st = o.T.state;
    const Geometry& g = o.g;
    const Eigen::MatrixXd& conc = o.conc();
    const std::vector<double>& curv = o.curvature();
    const int nc = c.num_cells, ns = static_cast<int>(st.species.size());
    std::vector<int> neighbours(nc, 0);
    for (int f : c.interior_faces) {
      ++neighbours[c.face_cell0[f]];
      ++neighbours[c.face_cell1[f]];
    }
    std::ostringstream s;
    s << "id,parent,birth_t,cx,cy,cz,volume,area,v_eq";
    for (const auto& sp : st.species) s << ",m_" << sp;
    for (const auto& sp : st.species) s << ",conc_" << sp;
    s << ",curvature,neighbours\n";
    for (int j = 0; j < nc; ++j) {
      s << st.id[j] << "," << st.parent[j] << "," << fmt17(st.birth_t[j]) << ","
        << fmt17(g.cell_centroid(0, j)) << "," << fmt17(g.cell_centroid(1, j)) << ","
        << fmt17(g.cell_centroid(2, j)) << "," << fmt17(g.cell_volume[j]) << "," << fmt17(g.cell_area[j])
        << "," << fmt17(st.v_eq[j]);
      for (int k = 0; k < ns; ++k) s << "," << fmt17(st.m(k, j));
      for (int k = 0; k < ns; ++k) s << "," << fmt17(conc(k, j));
      s << "," << fmt17(curv[j]) << "," << neighbours[j] << "\n";
    }
    write_file_atomic(dir_ + "/" + numbered("cells", o.n, ".csv"), s.str());
  }

 private:
  std::string dir_;
};

}  // namespace

std::unique_ptr<Observer> make_cells_observer(const ObserverSetup& s) {
  if (!s.sc.boolean("output", "cells")) return nullptr;
  return std::make_unique<CellsObserver>(s.dir);
}

}  // namespace tv::run
