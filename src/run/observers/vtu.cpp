// tissue_NNNN.vtu + tissue.pvd (output.vtu): the tissue with its cell fields, and the
// collection that lists every file with its time (ParaView).
#include "geometry/io.h"
#include "src/run/observer.h"
#include "src/scene/module_params.h"

namespace tv::run {
namespace {

class VtuObserver final : public Observer {
 public:
  VtuObserver(std::string dir, bool ascii) : dir_(std::move(dir)), ascii_(ascii) {}
  void write(const Output& o) override {
    const CellState& st = o.T.state;
    const Eigen::MatrixXd& conc = o.conc();
    const int nc = o.T.num_cells(), ns = static_cast<int>(st.species.size());
    CellFields fields;
    fields.emplace_back("id", std::vector<double>(st.id.begin(), st.id.end()));
    fields.emplace_back("volume", std::vector<double>(o.g.cell_volume.data(), o.g.cell_volume.data() + nc));
    fields.emplace_back("v_eq", st.v_eq);
    for (int k = 0; k < ns; ++k) {
      fields.emplace_back("m_" + st.species[k], std::vector<double>(nc));
      fields.emplace_back("conc_" + st.species[k], std::vector<double>(nc));
      for (int j = 0; j < nc; ++j) {
        fields[fields.size() - 2].second[j] = st.m(k, j);
        fields.back().second[j] = conc(k, j);
      }
    }
    fields.emplace_back("curvature", o.curvature());
    const std::string name = numbered("tissue", o.n, ".vtu");
    export_vtu(dir_ + "/" + name, o.T.topo, o.T.X, fields, {ascii_, &st.id, &st.parent, &st.birth_t});
    entries_ += "<DataSet timestep=\"" + fmt17(o.t) + "\" file=\"" + name + "\"/>\n";
    write_file_atomic(
        dir_ + "/tissue.pvd",
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n<Collection>\n" + entries_ +
            "</Collection>\n</VTKFile>\n");
  }

 private:
  std::string dir_;
  bool ascii_;           // output.vtu_format = "ascii" (default: zlib-compressed binary)
  std::string entries_;  // the collection's <DataSet> lines so far
};

}  // namespace

std::unique_ptr<Observer> make_vtu_observer(const ObserverSetup& s) {
  if (!s.sc.boolean("output", "vtu")) return nullptr;
  return std::make_unique<VtuObserver>(s.dir,
                                       scene::output_params(s.sc).vtu_format == scene::VtuFormat::Ascii);
}

}  // namespace tv::run
