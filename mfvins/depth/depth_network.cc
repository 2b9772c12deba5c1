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
  NetImpl(int c, int outputs) {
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
    head = register_module("head", torch::nn::Conv2d(Conv3(c1, outputs)));
  }
  static torch::Tensor Up(const torch::Tensor& x, const torch::Tensor& like) {
    return F::interpolate(x, F::InterpolateFuncOptions()
                                 .size(std::vector<int64_t>{like.size(2), like.size(3)})
                                 .mode(torch::kBilinear)
                                 .align_corners(false));
  }
  // Returns, at half resolution, the pre-sigmoid logits of inverse range (channel 0) and, with
  // the uncertainty output, the pre-softplus Laplace scale of log range (channel 1).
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
  torch::Tensor InverseRange(const torch::Tensor& out) const {
    return inv_min() + (inv_max() - inv_min()) * torch::sigmoid(out.slice(1, 0, 1));
  }
  // The Laplace scale b of log range (> 0), from the second output channel.
  static torch::Tensor LogRangeScale(const torch::Tensor& out) {
    return kMinScale + F::softplus(out.slice(1, 1, 2));
  }
  static constexpr double kMinScale = 0.005;
  double Uniform(double lo, double hi) {
    return lo + (hi - lo) * std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  }
  // The gray channel of one input (1 x H x W) changed as a camera might have seen it
  // differently; pixels outside the lens (zero bearing) stay zero.
  torch::Tensor Augment(const torch::Tensor& gray, const torch::Tensor& valid,
                        const DepthAugmentation& a) {
    torch::Tensor g = gray * Uniform(a.gain_min, a.gain_max);
    // Saturation: a bright lamp or a sunlit patch clips at the sensor's top.
    g = torch::clamp_max(g, Uniform(a.clip_min, a.clip_max));
    g = g + torch::randn_like(g) * Uniform(0.0, a.noise_max);
    if (Uniform(0.0, 1.0) < a.blur_probability)
      g = F::avg_pool2d(g.unsqueeze(0),
                        F::AvgPool2dFuncOptions(3).stride(1).padding(1).count_include_pad(false))
              .squeeze(0);
    return g * valid;
  }
  torch::Tensor Batch(const std::vector<const DepthSample*>& batch, bool targets,
                      const std::vector<bool>& flip, const DepthAugmentation* augment = nullptr) {
    std::vector<torch::Tensor> t;
    for (size_t i = 0; i < batch.size(); ++i) {
      torch::Tensor x = targets ? ToTensor(batch[i]->target, 1) : ToTensor(batch[i]->input, 4);
      if (!targets && augment && augment->enabled) {
        const torch::Tensor valid = (x.slice(0, 1, 4).abs().sum(0, true) > 0).to(torch::kFloat32);
        x = torch::cat({Augment(x.slice(0, 0, 1), valid, *augment), x.slice(0, 1, 4)}, 0);
      }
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
                           const std::vector<bool>& flip,
                           const DepthAugmentation* augment = nullptr) {
    for (const DepthSample* s : batch) {
      if (s->input.type() != CV_32FC4 || s->input.rows != options.input_height ||
          s->input.cols != options.input_width || s->target.type() != CV_32F ||
          s->target.rows != options.input_height / 2 || s->target.cols != options.input_width / 2)
        throw std::invalid_argument("DepthNetwork: a sample's input or target has the wrong size");
    }
    const torch::Tensor x = Batch(batch, false, flip, augment);
    const torch::Tensor target = Batch(batch, true, flip);
    const torch::Tensor out = net->forward(x);
    const torch::Tensor inv = InverseRange(out);
    const torch::Tensor mask = (target > 0).to(torch::kFloat32);
    const torch::Tensor log_target = torch::log(torch::clamp_min(target, 1e-3));
    torch::Tensor per_pixel = torch::abs(-torch::log(inv) - log_target);
    if (options.uncertainty) {
      // Laplace negative log-likelihood of log range (up to log 2).
      const torch::Tensor b = LogRangeScale(out);
      per_pixel = per_pixel / b + torch::log(b);
    }
    const torch::Tensor data = (per_pixel * mask).sum() / torch::clamp_min(mask.sum(), 1.0);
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
  impl_->net = Net(options.channels, options.uncertainty ? 2 : 1);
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
  archive.write(
      "mfvins_depth_options",
      torch::tensor({2.0, double(o.input_width), double(o.input_height), double(o.channels),
                     o.min_range, o.max_range, o.smoothness, o.uncertainty ? 1.0 : 0.0},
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
  // Version 1: seven entries, no uncertainty output; version 2 adds its flag.
  const bool v1 = meta.dim() == 1 && meta.numel() == 7 && meta[0].item<double>() == 1.0;
  const bool v2 = meta.dim() == 1 && meta.numel() == 8 && meta[0].item<double>() == 2.0;
  if (!v1 && !v2) throw std::runtime_error(path + ": depth model of an unknown version");
  DepthNetworkOptions o;
  o.input_width = static_cast<int>(meta[1].item<double>());
  o.input_height = static_cast<int>(meta[2].item<double>());
  o.channels = static_cast<int>(meta[3].item<double>());
  o.min_range = meta[4].item<double>();
  o.max_range = meta[5].item<double>();
  o.smoothness = meta[6].item<double>();
  o.uncertainty = v2 && meta[7].item<double>() != 0.0;
  DepthNetwork net(o);
  try {
    net.impl_->net->load(archive);
  } catch (const c10::Error&) {
    throw std::runtime_error(path + ": depth model weights do not match its options");
  }
  return net;
}

std::vector<cv::Mat> DepthNetwork::Predict(const std::vector<cv::Mat>& inputs,
                                           std::vector<cv::Mat>* sigma_rel) const {
  std::vector<cv::Mat> out;
  if (sigma_rel) sigma_rel->clear();
  if (inputs.empty()) return out;
  torch::NoGradGuard no_grad;
  impl_->net->eval();
  std::vector<torch::Tensor> t;
  for (const cv::Mat& m : inputs) {
    if (m.type() != CV_32FC4 || m.rows != options().input_height || m.cols != options().input_width)
      throw std::invalid_argument("DepthNetwork::Predict: input of the wrong size or type");
    t.push_back(ToTensor(m, 4));
  }
  const torch::Tensor net_out = impl_->net->forward(torch::stack(t));
  const torch::Tensor range = (1.0 / impl_->InverseRange(net_out)).contiguous();
  torch::Tensor sigma;
  if (sigma_rel && options().uncertainty)
    sigma = (std::sqrt(2.0) * Impl::LogRangeScale(net_out)).contiguous();
  auto to_mat = [](const torch::Tensor& x) {
    cv::Mat m(static_cast<int>(x.size(1)), static_cast<int>(x.size(2)), CV_32F);
    std::memcpy(m.data, x.data_ptr<float>(), sizeof(float) * m.total());
    return m;
  };
  for (int64_t i = 0; i < range.size(0); ++i) {
    out.push_back(to_mat(range[i]));
    if (sigma_rel) sigma_rel->push_back(sigma.defined() ? to_mat(sigma[i]) : cv::Mat());
  }
  return out;
}

double DepthNetwork::Loss(const std::vector<const DepthSample*>& batch) const {
  torch::NoGradGuard no_grad;
  impl_->net->eval();
  return impl_->LossTensor(batch, std::vector<bool>(batch.size(), false)).item<double>();
}

double DepthNetwork::TrainStep(const std::vector<const DepthSample*>& batch, double learning_rate,
                               bool flip, const DepthAugmentation& augmentation) {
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
  torch::Tensor loss = impl_->LossTensor(batch, flips, &augmentation);
  loss.backward();
  impl_->optimizer->step();
  return loss.item<double>();
}

}  // namespace mfvins::depth
