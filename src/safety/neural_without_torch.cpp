// The neural predictor in a build without LibTorch (the Python extension):
// loading or fitting one stops with an error that says why.
#include "base/error.h"
#include "safety/neural.h"

namespace sarad::safety {
namespace {

[[noreturn]] void refuse() {
  throw InputError(
      "the neural collision predictor needs LibTorch, which this build of sarad leaves out (the Python "
      "extension has none): use a gbdt-lr predictor (sarad fit-predictor --kind gbdt-lr)");
}

}  // namespace

void require_neural_predictor() { refuse(); }

struct NeuralPredictor::Impl {};

NeuralPredictor::~NeuralPredictor() = default;

std::unique_ptr<NeuralPredictor> NeuralPredictor::fit(const Dataset&, const std::vector<size_t>&,
                                                      const std::vector<size_t>&, const sim::EnvConfig&,
                                                      const NeuralOptions&, double) {
  refuse();
}

std::unique_ptr<NeuralPredictor> NeuralPredictor::from_section(const std::string&, const sim::EnvConfig&) {
  refuse();
}

std::string NeuralPredictor::section() const { refuse(); }

double NeuralPredictor::risk_of_features(const float*) { refuse(); }

}  // namespace sarad::safety
