// Learned depth in a build without LibTorch: every way of getting a network says so.
#include <stdexcept>

#include "mfvins/depth/depth_network.h"

namespace mfvins::depth {
namespace {
[[noreturn]] void NoTorch() {
  throw std::runtime_error(
      "learned depth needs LibTorch: install libtorch-dev (ci/install_deps.sh) and rebuild");
}
}  // namespace

bool HaveTorch() { return false; }
struct DepthNetwork::Impl {
  DepthNetworkOptions options;
};
DepthNetwork::DepthNetwork(const DepthNetworkOptions&, uint64_t) { NoTorch(); }
DepthNetwork::~DepthNetwork() = default;
DepthNetwork::DepthNetwork(DepthNetwork&&) noexcept = default;
DepthNetwork& DepthNetwork::operator=(DepthNetwork&&) noexcept = default;
DepthNetwork DepthNetwork::Load(const std::string&) { NoTorch(); }
void DepthNetwork::Save(const std::string&) const { NoTorch(); }
const DepthNetworkOptions& DepthNetwork::options() const { return impl_->options; }
int64_t DepthNetwork::parameter_count() const { return 0; }
void DepthNetwork::SetThreads(int) {}
std::vector<cv::Mat> DepthNetwork::Predict(const std::vector<cv::Mat>&,
                                           std::vector<cv::Mat>*) const {
  NoTorch();
}
double DepthNetwork::Loss(const std::vector<const DepthSample*>&) const { NoTorch(); }
double DepthNetwork::TrainStep(const std::vector<const DepthSample*>&, double, bool,
                               const DepthAugmentation&) {
  NoTorch();
}

}  // namespace mfvins::depth
