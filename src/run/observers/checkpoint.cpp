// checkpoint_NNNN.tvc (output.checkpoint): the run's exact restart state at each output.
#include "src/run/observer.h"

namespace tv::run {
namespace {

class CheckpointObserver final : public Observer {
 public:
  explicit CheckpointObserver(std::string dir) : dir_(std::move(dir)) {}
  void write(const Output& o) override {
    o.run.write_run_checkpoint(dir_ + "/" + numbered("checkpoint", o.n, ".tvc"), o.n + 1, true);
  }

 private:
  std::string dir_;
};

}  // namespace

std::unique_ptr<Observer> make_checkpoint_observer(const ObserverSetup& s) {
  if (!s.sc.boolean("output", "checkpoint")) return nullptr;
  return std::make_unique<CheckpointObserver>(s.dir);
}

}  // namespace tv::run
