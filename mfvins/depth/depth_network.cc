#include "mfvins/depth/depth_network.h"

#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <random>
#include <stdexcept>

namespace mfvins::depth {
namespace {

namespace F = torch::nn::functional;

torch::nn::Conv2dOptions Conv3(int in, int out, int stride = 1) {
  return torch::nn::Conv2dOptions(in, out, 3).stride(stride).padding(1);
}

// Encoder: four stride-2 levels (two 3x3 convolutions each). Decoder: bilinear upsampling,
// concatenation with the encoder level of the same size, one 3x3 convolution; the head
// predicts at the first level (half the input resolution).
struct NetImpl : torch::nn::Module {
  explicit NetImpl(int c) {
    const int c1 = c, c2 = 2 * c, c3 = 4 * c, c4 = 6 * c;
    e1a = register_module("e1a", torch::nn::Conv2d(Conv3(4, c1, 2)));
    e1b = register_module("e1b", torch::nn::Conv2d(Conv3(c1, c1)));
    e2a = register_module("e2a", torch::nn::Conv2d(Conv3(c1, c2, 2)));
    e2b = register_module("e2b", torch::nn::Conv2d(Conv3(c2, c2)));
    e3a = register_module("e3a", torch::nn::Conv2d(Conv3(c2, c3, 2)));
    e3b = register_module("e3b", torch::nn::Conv2d(Conv3(c3, c3)));
    e4a = register_module("e4a", torch::nn::Conv2d(Conv3(c3, c4, 2)));
    e4b = register_module("e4b", torch::nn::Conv2d(Conv3(c4, c4)));
    d3 = register_module("d3", torch::nn::Conv2d(Conv3(c4 + c3, c3)));
    d2 = register_module("d2", torch::nn::Conv2d(Conv3(c3 + c2, c2)));
    d1 = register_module("d1", torch::nn::Conv2d(Conv3(c2 + c1, c1)));
    head = register_module("head", torch::nn::Conv2d(Conv3(c1, 1)));
  }
  static torch::Tensor Up(const torch::Tensor& x, const torch::Tensor& like) {
    return F::interpolate(x, F::InterpolateFuncOptions()
                                 .size(std::vector<int64_t>{like.size(2), like.size(3)})
                                 .mode(torch::kBilinear)
                                 .align_corners(false));
  }
  // Returns the pre-sigmoid logits at half resolution.
  torch::Tensor forward(const torch::Tensor& x) {
    const torch::Tensor a = torch::elu(e1b(torch::elu(e1a(x))));
    const torch::Tensor b = torch::elu(e2b(torch::elu(e2a(a))));
    const torch::Tensor c = torch::elu(e3b(torch::elu(e3a(b))));
    const torch::Tensor d = torch::elu(e4b(torch::elu(e4a(c))));
    torch::Tensor y = torch::elu(d3(torch::cat({Up(d, c), c}, 1)));
    y = torch::elu(d2(torch::cat({Up(y, b), b}, 1)));
    y = torch::elu(d1(torch::cat({Up(y, a), a}, 1)));
    return head(y);
  }
  torch::nn::Conv2d e1a{nullptr}, e1b{nullptr}, e2a{nullptr}, e2b{nullptr}, e3a{nullptr},
      e3b{nullptr}, e4a{nullptr}, e4b{nullptr}, d3{nullptr}, d2{nullptr}, d1{nullptr},
      head{nullptr};
};
TORCH_MODULE(Net);

torch::Tensor ToTensor(const cv::Mat& m, int channels) {
  cv::Mat c = m.isContinuous() ? m : m.clone();
  return torch::from_blob(c.data, {c.rows, c.cols, channels}, torch::kFloat32)
      .permute({2, 0, 1})
      .clone();
}

}  // namespace

bool HaveTorch() { return true; }

struct DepthNetwork::Impl {
  DepthNetworkOptions options;
  Net net{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer;
  std::mt19937_64 rng;

  double inv_min() const { return 1.0 / options.max_range; }
  double inv_max() const { return 1.0 / options.min_range; }
  torch::Tensor InverseRange(const torch::Tensor& logits) const {
    return inv_min() + (inv_max() - inv_min()) * torch::sigmoid(logits);
  }
  torch::Tensor Batch(const std::vector<const DepthSample*>& batch, bool targets,
                      const std::vector<bool>& flip) const {
    std::vector<torch::Tensor> t;
    for (size_t i = 0; i < batch.size(); ++i) {
      torch::Tensor x = targets ? ToTensor(batch[i]->target, 1) : ToTensor(batch[i]->input, 4);
      if (flip[i]) {
        // Mirror the image (and target); the bearing channels are symmetric as they are.
        if (targets) {
          x = x.flip({2});
        } else {
          x = torch::cat({x.slice(0, 0, 1).flip({2}), x.slice(0, 1, 4)}, 0);
        }
      }
      t.push_back(x);
    }
    return torch::stack(t);
  }
  torch::Tensor LossTensor(const std::vector<const DepthSample*>& batch,
                           const std::vector<bool>& flip) {
    for (const DepthSample* s : batch) {
      if (s->input.type() != CV_32FC4 || s->input.rows != options.input_height ||
          s->input.cols != options.input_width || s->target.type() != CV_32F ||
          s->target.rows != options.input_height / 2 || s->target.cols != options.input_width / 2)
        throw std::invalid_argument("DepthNetwork: a sample's input or target has the wrong size");
    }
    const torch::Tensor x = Batch(batch, false, flip);
    const torch::Tensor target = Batch(batch, true, flip);
    const torch::Tensor inv = InverseRange(net->forward(x));
    const torch::Tensor mask = (target > 0).to(torch::kFloat32);
    const torch::Tensor log_target = torch::log(torch::clamp_min(target, 1e-3));
    const torch::Tensor data = (torch::abs(-torch::log(inv) - log_target) * mask).sum() /
                               torch::clamp_min(mask.sum(), 1.0);
    // Edge-aware smoothness of log inverse range at output resolution.
    const torch::Tensor gray = F::avg_pool2d(x.slice(1, 0, 1), F::AvgPool2dFuncOptions(2));
    const torch::Tensor li = torch::log(inv);
    auto dx = [](const torch::Tensor& t) { return t.slice(3, 1) - t.slice(3, 0, -1); };
    auto dy = [](const torch::Tensor& t) { return t.slice(2, 1) - t.slice(2, 0, -1); };
    const torch::Tensor smooth = (torch::abs(dx(li)) * torch::exp(-torch::abs(dx(gray)))).mean() +
                                 (torch::abs(dy(li)) * torch::exp(-torch::abs(dy(gray)))).mean();
    return data + options.smoothness * smooth;
  }
};

DepthNetwork::DepthNetwork(const DepthNetworkOptions& options, uint64_t seed)
    : impl_(std::make_unique<Impl>()) {
  if (options.input_width % 16 || options.input_height % 16 || options.channels < 1 ||
      !(options.min_range > 0 && options.max_range > options.min_range))
    throw std::invalid_argument(
        "DepthNetwork: input size must be a multiple of 16 and 0 < min_range < max_range");
  impl_->options = options;
  torch::manual_seed(seed);
  impl_->rng.seed(seed);
  impl_->net = Net(options.channels);
}

DepthNetwork::~DepthNetwork() = default;
DepthNetwork::DepthNetwork(DepthNetwork&&) noexcept = default;
DepthNetwork& DepthNetwork::operator=(DepthNetwork&&) noexcept = default;

const DepthNetworkOptions& DepthNetwork::options() const { return impl_->options; }

int64_t DepthNetwork::parameter_count() const {
  int64_t n = 0;
  for (const torch::Tensor& p : impl_->net->parameters()) n += p.numel();
  return n;
}

void DepthNetwork::SetThreads(int threads) { torch::set_num_threads(std::max(1, threads)); }

void DepthNetwork::Save(const std::string& path) const {
  torch::serialize::OutputArchive archive;
  impl_->net->save(archive);
  const DepthNetworkOptions& o = impl_->options;
  archive.write("mfvins_depth_options",
                torch::tensor({1.0, double(o.input_width), double(o.input_height),
                               double(o.channels), o.min_range, o.max_range, o.smoothness},
                              torch::kFloat64));
  try {
    archive.save_to(path);
  } catch (const c10::Error&) {
    throw std::runtime_error(path + ": cannot write the depth model");
  }
}

DepthNetwork DepthNetwork::Load(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw std::runtime_error(path +
                             ": depth model not found (train one with `mfvins depth train`)");
  torch::serialize::InputArchive archive;
  torch::Tensor meta;
  try {
    archive.load_from(path);
    archive.read("mfvins_depth_options", meta);
  } catch (const c10::Error&) {
    throw std::runtime_error(path + ": not an MFVINS depth model (or a damaged one)");
  }
  if (meta.dim() != 1 || meta.numel() != 7 || meta[0].item<double>() != 1.0)
    throw std::runtime_error(path + ": depth model of an unknown version");
  DepthNetworkOptions o;
  o.input_width = static_cast<int>(meta[1].item<double>());
  o.input_height = static_cast<int>(meta[2].item<double>());
  o.channels = static_cast<int>(meta[3].item<double>());
  o.min_range = meta[4].item<double>();
  o.max_range = meta[5].item<double>();
  o.smoothness = meta[6].item<double>();
  DepthNetwork net(o);
  try {
    net.impl_->net->load(archive);
  } catch (const c10::Error&) {
    throw std::runtime_error(path + ": depth model weights do not match its options");
  }
  return net;
}

std::vector<cv::Mat> DepthNetwork::Predict(const std::vector<cv::Mat>& inputs) const {
  std::vector<cv::Mat> out;
  if (inputs.empty()) return out;
  torch::NoGradGuard no_grad;
  impl_->net->eval();
  std::vector<torch::Tensor> t;
  for (const cv::Mat& m : inputs) {
    if (m.type() != CV_32FC4 || m.rows != options().input_height || m.cols != options().input_width)
      throw std::invalid_argument("DepthNetwork::Predict: input of the wrong size or type");
    t.push_back(ToTensor(m, 4));
  }
  const torch::Tensor range =
      (1.0 / impl_->InverseRange(impl_->net->forward(torch::stack(t)))).contiguous();
  for (int64_t i = 0; i < range.size(0); ++i) {
    cv::Mat m(static_cast<int>(range.size(2)), static_cast<int>(range.size(3)), CV_32F);
    std::memcpy(m.data, range[i].data_ptr<float>(), sizeof(float) * m.total());
    out.push_back(m);
  }
  return out;
}

double DepthNetwork::Loss(const std::vector<const DepthSample*>& batch) const {
  torch::NoGradGuard no_grad;
  impl_->net->eval();
  return impl_->LossTensor(batch, std::vector<bool>(batch.size(), false)).item<double>();
}

double DepthNetwork::TrainStep(const std::vector<const DepthSample*>& batch, double learning_rate,
                               bool flip) {
  if (batch.empty()) return 0.0;
  impl_->net->train();
  if (!impl_->optimizer)
    impl_->optimizer = std::make_unique<torch::optim::Adam>(
        impl_->net->parameters(), torch::optim::AdamOptions(learning_rate));
  for (auto& group : impl_->optimizer->param_groups())
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(learning_rate);
  std::vector<bool> flips(batch.size(), false);
  if (flip)
    for (size_t i = 0; i < flips.size(); ++i) flips[i] = (impl_->rng() & 1u) != 0;
  impl_->optimizer->zero_grad();
  torch::Tensor loss = impl_->LossTensor(batch, flips);
  loss.backward();
  impl_->optimizer->step();
  return loss.item<double>();
}

}  // namespace mfvins::depth
