// topology_ops.csv (reconnection.log): one row per I->H / H->I attempt since the run started,
// appended at each output (docs/outputs.md).
#include <fstream>

#include "src/run/observer.h"

namespace tv::run {
namespace {

class TopologyOpsObserver final : public Observer {
 public:
  explicit TopologyOpsObserver(std::string dir) : path_(std::move(dir) + "/topology_ops.csv") {}
  void begin() override {
    f_.open(path_, std::ios::trunc);
    if (!f_) throw WriteError(path_ + ": cannot open for writing");
    f_ << "t,op,outcome,length,x,y,z,v0,v1,v2\n";
  }
  void write(const Output& o) override { append(o.ops); }
  // after the last output: the attempts up to the end, among them those before a failure
  void finish(bool, const topo::OpStats& pending) override { append(pending); }

 private:
  void append(const topo::OpStats& ops) {
    for (const topo::OpEvent& e : ops.events)
      f_ << fmt17(e.t) << "," << e.op << "," << e.outcome << "," << fmt17(e.length) << "," << fmt17(e.at.x())
        << "," << fmt17(e.at.y()) << "," << fmt17(e.at.z()) << "," << e.v[0] << "," << e.v[1] << ","
        << (e.v[2] >= 0 ? std::to_string(e.v[2]) : std::string()) << "\n";
    f_.flush();
    if (!f_) throw WriteError(path_ + ": cannot write");
  }
  std::string path_;
  std::ofstream f_;
};

}  // namespace

std::unique_ptr<Observer> make_topology_ops_observer(const ObserverSetup& s) {
  if (!s.sc.has("reconnection") || !s.sc.boolean("reconnection", "log")) return nullptr;
  return std::make_unique<TopologyOpsObserver>(s.dir);
}

}  // namespace tv::run
