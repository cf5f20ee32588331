// series.csv: one row per output (time, size, spots, energy, concentration statistics,
// topology operations since the last row, wall time).
#include <algorithm>
#include <fstream>

#include "src/analysis/analysis.h"
#include "src/run/observer.h"

namespace tv::run {
namespace {

class SeriesObserver final : public Observer {
 public:
  SeriesObserver(std::string path, std::vector<std::string> species, std::string spot_species,
                 double spot_threshold)
      : path_(std::move(path)),
        species_(std::move(species)),
        spot_species_(std::move(spot_species)),
        threshold_(spot_threshold) {}

  void begin() override {
    f_.open(path_, std::ios::trunc);
    if (!f_) throw WriteError(path_ + ": cannot open for writing");
    f_ << "t,cells,vertices,spots,energy";
    for (const auto& s : species_) f_ << ",conc_" << s << "_mean,conc_" << s << "_min,conc_" << s << "_max";
    f_ << ",ih,hi,sliver,divisions,rejected_ops,wall_s\n";
  }

  void write(const Output& o) override {
    const Eigen::MatrixXd& conc = o.conc();
    const int nc = o.T.num_cells(), ns = static_cast<int>(conc.rows());
    f_ << fmt17(o.t) << "," << nc << "," << o.T.X.cols() << "," << spots(o) << ",";
    if (o.energy) f_ << fmt17(*o.energy);
    for (int k = 0; k < ns; ++k)
      f_ << "," << fmt17(conc.row(k).mean()) << "," << fmt17(conc.row(k).minCoeff()) << ","
         << fmt17(conc.row(k).maxCoeff());
    f_ << "," << o.ops.ih << "," << o.ops.hi << "," << o.ops.sliver << "," << o.ops.divisions << "," << o.ops.rejected_total() << ","
       << fmt17(o.wall_s) << "\n";
    f_.flush();
  }

 private:
  // Spots of output.species (default "A": the activator of the built-in laws), else the first species.
  int spots(const Output& o) const {
    const auto& species = o.T.state.species;
    if (species.empty()) return 0;
    int row = 0;
    for (int k = 0; k < static_cast<int>(species.size()); ++k)
      if (species[k] == spot_species_) row = k;
    const int nc = o.T.num_cells();
    std::vector<double> a(nc);
    for (int j = 0; j < nc; ++j) a[j] = o.conc()(row, j);  // conc is column-major: rows are strided
    return analysis::find_spots(o.T.topo, a, threshold_).count;
  }
  std::string path_;
  std::vector<std::string> species_;
  std::string spot_species_;
  double threshold_;
  std::ofstream f_;
};

}  // namespace

std::unique_ptr<Observer> make_series_observer(const ObserverSetup& s) {
  const double thr = s.sc.has("growth") ? s.sc.real("growth", "rho_sw") : 0.5;
  const std::string& spot = s.sc.text("output", "species");
  const auto& sp = s.T.state.species;
  if (spot != "A" && std::find(sp.begin(), sp.end(), spot) == sp.end())
    throw InvalidInput(s.sc.source() + ": output.species = \"" + spot + "\" is not a species of the run");
  return std::make_unique<SeriesObserver>(s.dir + "/series.csv", sp, spot, thr);
}

}  // namespace tv::run
