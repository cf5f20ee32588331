// adjacency_NNNN.csv (output.adjacency): one row per shared face, by stable cell ids.
#include <sstream>

#include "geometry/io.h"
#include "src/run/observer.h"

namespace tv::run {
namespace {

class AdjacencyObserver final : public Observer {
 public:
  explicit AdjacencyObserver(std::string dir) : dir_(std::move(dir)) {}
  void write(const Output& o) override {
    const Compiled& c = o.T.topo;
    const CellState& st = o.T.state;
    std::ostringstream s;
    s << "cell_a,cell_b,shared_area\n";
    for (int fi : c.interior_faces)
      s << st.id[c.face_cell0[fi]] << "," << st.id[c.face_cell1[fi]] << "," << fmt17(o.g.face_area[fi])
        << "\n";
    write_file_atomic(dir_ + "/" + numbered("adjacency", o.n, ".csv"), s.str());
  }

 private:
  std::string dir_;
};

}  // namespace

std::unique_ptr<Observer> make_adjacency_observer(const ObserverSetup& s) {
  if (!s.sc.boolean("output", "adjacency")) return nullptr;
  return std::make_unique<AdjacencyObserver>(s.dir);
}

}  // namespace tv::run
