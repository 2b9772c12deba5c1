#include "apps/depth_command.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "mfvins/depth/learned_depth.h"
#include "mfvins/io/euroc_dataset.h"
#include "sim/depth_training.h"

namespace mfvins::app {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct TrainOptions {
  std::vector<std::string> scenarios;
  std::string validation;
  std::string out = "models/fisheye_depth.pt";
  std::string root = ".";
  std::string lidar = "config/lidar.yaml";
  double every = 1.0, accumulate = 0.4, lr = 1e-3;
  int steps = 5000, batch = 8, threads = 1, log_every = 250;
  uint64_t seed = 7;
  depth::DepthNetworkOptions net = [] {
    depth::DepthNetworkOptions n;
    n.uncertainty = true;
    return n;
  }();
  depth::DepthAugmentation augment = [] {
    depth::DepthAugmentation a;
    a.enabled = true;
    return a;
  }();
};

sim::Simulation MakeSim(const std::string& scenario, const std::string& root,
                        const std::string& lidar) {
  sim::SimulationOptions so;
  so.imu = false;
  so.lidar_config = (fs::path(root) / lidar).string();
  return sim::Simulation(sim::LoadScenario(scenario, root), so);
}

// The range bins the errors are also given in [m].
constexpr double kBinEdges[] = {0.0, 2.0, 5.0, 10.0, 20.0};
constexpr int kBins = 4;

// Errors of the network on frames with truth, at full camera resolution.
struct EvalResult {
  depth::DepthErrors all, near;  // near: truth within 20 m (the depth hook's delta)
  depth::DepthErrors within10;   // truth within 10 m
  std::vector<depth::DepthErrors> per_camera;
  std::vector<depth::DepthErrors> bins;  // truth in (kBinEdges[k], kBinEdges[k + 1]]
  double ms_per_camera = 0.0;
  // The uncertainty output, within 10 m: per band of the predicted relative sigma, the share
  // of pixels in it, their AbsRel, and the share whose |log error| is within their sigma (a
  // Laplace distribution puts 1 - exp(-sqrt 2) = 0.757 there).
  struct SigmaBand {
    double pixels = 0, abs_rel = 0, covered = 0;
  };
  std::vector<SigmaBand> sigma_bands;  // sigma in (kSigmaEdges[k], kSigmaEdges[k + 1]]
};
constexpr double kSigmaEdges[] = {0.0, 0.05, 0.1, 0.2, 1e9};
constexpr int kSigmaBands = 4;

cv::Mat InverseColour(const cv::Mat& range) {
  cv::Mat inv(range.size(), CV_8U, cv::Scalar(0));
  for (int v = 0; v < range.rows; ++v)
    for (int u = 0; u < range.cols; ++u) {
      const float r = range.at<float>(v, u);
      if (r > 0) inv.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(255.0 / r);  // 0..1 / m
    }
  cv::Mat c;
  cv::applyColorMap(inv, c, cv::COLORMAP_MAGMA);
  return c;
}

EvalResult Evaluate(depth::LearnedDepth& ld, const std::vector<sim::DepthDataFrame>& frames,
                    double max_range, const std::string& images_dir = "") {
  EvalResult r;
  std::vector<double> sums(6, 0.0);
  auto add = [](depth::DepthErrors& acc, const depth::DepthErrors& e) {
    const double n0 = acc.pixels, n1 = e.pixels, n = n0 + n1;
    if (n == 0) return;
    acc.abs_rel = (acc.abs_rel * n0 + e.abs_rel * n1) / n;
    acc.sq_rel = (acc.sq_rel * n0 + e.sq_rel * n1) / n;
    acc.rmse = std::sqrt((acc.rmse * acc.rmse * n0 + e.rmse * e.rmse * n1) / n);
    acc.log_rmse = std::sqrt((acc.log_rmse * acc.log_rmse * n0 + e.log_rmse * e.log_rmse * n1) / n);
    acc.delta1 = (acc.delta1 * n0 + e.delta1 * n1) / n;
    acc.log_bias = (acc.log_bias * n0 + e.log_bias * n1) / n;
    acc.pixels += e.pixels;
  };
  if (ld.has_uncertainty()) r.sigma_bands.resize(kSigmaBands);
  for (const sim::DepthDataFrame& f : frames) {
    std::vector<cv::Mat> sigmas;
    const std::vector<cv::Mat> ranges = ld.Infer(f.images, &sigmas);
    for (size_t i = 0; i < sigmas.size() && !r.sigma_bands.empty(); ++i) {
      if (sigmas[i].empty()) continue;
      for (int v = 0; v < ranges[i].rows; ++v)
        for (int u = 0; u < ranges[i].cols; ++u) {
          const float d = ranges[i].at<float>(v, u), g = f.truth[i].at<float>(v, u),
                      s = sigmas[i].at<float>(v, u);
          if (!(d > 0 && g > 0 && g <= 10.0 && s > 0)) continue;
          int k = 0;
          while (k + 1 < kSigmaBands && s > kSigmaEdges[k + 1]) ++k;
          EvalResult::SigmaBand& b = r.sigma_bands[k];
          b.pixels += 1;
          b.abs_rel += std::abs(d - g) / g;
          b.covered += std::abs(std::log(d / g)) <= s ? 1 : 0;
        }
    }
    if (r.per_camera.size() < ranges.size()) r.per_camera.resize(ranges.size());
    if (!images_dir.empty()) {
      // Per camera a row: the image, the true inverse range, the network's (same colours).
      std::vector<cv::Mat> rows;
      for (size_t i = 0; i < ranges.size(); ++i) {
        cv::Mat g, row;
        cv::cvtColor(f.images[i], g, cv::COLOR_GRAY2BGR);
        cv::hconcat(std::vector<cv::Mat>{g, InverseColour(f.truth[i]), InverseColour(ranges[i])},
                    row);
        rows.push_back(row);
      }
      cv::Mat m;
      cv::vconcat(rows, m);
      cv::resize(m, m, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
      char name[64];
      std::snprintf(name, sizeof(name), "frame_%07.2f.png", f.t);
      fs::create_directories(images_dir);
      cv::imwrite((fs::path(images_dir) / name).string(), m);
    }
    for (size_t i = 0; i < ranges.size(); ++i) {
      const depth::DepthErrors e = depth::CompareDepth(ranges[i], f.truth[i], max_range);
      add(r.all, e);
      add(r.per_camera[i], e);
      add(r.near, depth::CompareDepth(ranges[i], f.truth[i], 20.0));
      add(r.within10, depth::CompareDepth(ranges[i], f.truth[i], 10.0));
      r.bins.resize(kBins);
      for (int k = 0; k < kBins; ++k)
        add(r.bins[k],
            depth::CompareDepth(ranges[i], f.truth[i], kBinEdges[k + 1], cv::Mat(), kBinEdges[k]));
    }
  }
  r.ms_per_camera = ld.ms_per_camera();
  return r;
}

std::string ErrorsLine(const depth::DepthErrors& e) {
  char b[160];
  std::snprintf(b, sizeof(b),
                "AbsRel %.3f, SqRel %.3f, RMSE %.2f m, delta<1.25 %.3f, log bias %+.3f (%zu px)",
                e.abs_rel, e.sq_rel, e.rmse, e.delta1, e.log_bias, e.pixels);
  return b;
}

// 16-bit PNG of inverse range in units of 1e-4 / m, and a colour preview.
void WriteInverseDepth(const cv::Mat& range, const std::string& stem) {
  cv::Mat inv(range.size(), CV_16U, cv::Scalar(0));
  for (int v = 0; v < range.rows; ++v)
    for (int u = 0; u < range.cols; ++u) {
      const float r = range.at<float>(v, u);
      if (r > 0) inv.at<uint16_t>(v, u) = cv::saturate_cast<uint16_t>(1e4 / r);
    }
  cv::imwrite(stem + ".png", inv);
  cv::Mat vis;
  inv.convertTo(vis, CV_8U, 255.0 / 10000.0);  // 0..1 / m
  cv::applyColorMap(vis, vis, cv::COLORMAP_MAGMA);
  cv::imwrite(stem + "_preview.jpg", vis);
}

}  // namespace

void AddDepthCommand(CLI::App& app) {
  CLI::App* dep = app.add_subcommand("depth", "Learned fisheye depth (MFVINS(D))");
  dep->require_subcommand(1);

  // ---- train
  auto o = std::make_shared<TrainOptions>();
  CLI::App* train = dep->add_subcommand(
      "train", "Train the depth network on LiDAR projected into rendered fisheye images");
  train->add_option("--scenarios", o->scenarios, "Training scenario YAMLs (scenarios/training/)")
      ->required();
  train->add_option("--validation", o->validation, "Held-out scenario, evaluated while training");
  train->add_option("--out", o->out, "Model file")->capture_default_str();
  train->add_option("--root", o->root, "Folder the scenarios' paths are relative to")
      ->capture_default_str();
  train->add_option("--lidar", o->lidar, "LiDAR configuration")->capture_default_str();
  train->add_option("--every", o->every, "Seconds between frames")->capture_default_str();
  train->add_option("--accumulate", o->accumulate, "LiDAR scans this many seconds either side")
      ->capture_default_str();
  train->add_option("--steps", o->steps, "Optimizer steps")->capture_default_str();
  train->add_option("--batch", o->batch, "Images per step")->capture_default_str();
  train->add_option("--lr", o->lr, "Adam learning rate (cosine decay to a twentieth)")
      ->capture_default_str();
  train->add_option("--seed", o->seed, "Initialization and sampling seed")->capture_default_str();
  train->add_option("--threads", o->threads, "Torch threads")->capture_default_str();
  train->add_option("--channels", o->net.channels, "First-level channels")->capture_default_str();
  train->add_option("--width", o->net.input_width, "Input width")->capture_default_str();
  train->add_option("--height", o->net.input_height, "Input height")->capture_default_str();
  train->add_option("--log-every", o->log_every, "Steps between log lines")->capture_default_str();
  train
      ->add_flag("--uncertainty,!--no-uncertainty", o->net.uncertainty,
                 "Second output: each pixel's Laplace scale of log range, trained by its NLL")
      ->capture_default_str();
  train
      ->add_flag("--augment,!--no-augment", o->augment.enabled,
                 "Photometric augmentation: contrast, saturation, read noise, blur")
      ->capture_default_str();
  train->callback([o]() {
    const auto t0 = Clock::now();
    depth::DepthNetwork::SetThreads(o->threads);
    std::vector<depth::DepthSample> samples;
    size_t targets = 0;
    for (const std::string& path : o->scenarios) {
      sim::Simulation sim = MakeSim(path, o->root, o->lidar);
      sim::DepthDataOptions d;
      d.every = o->every;
      d.accumulate_s = o->accumulate;
      std::vector<sim::DepthDataFrame> frames = sim::MakeDepthData(sim, o->net, d);
      for (auto& f : frames)
        for (auto& s : f.camera) {
          targets += static_cast<size_t>(cv::countNonZero(s.target));
          samples.push_back(std::move(s));
        }
      std::printf("%s (garage seed %llu): %zu frames, %zu images so far, %.1f targets per image\n",
                  sim.scenario().name.c_str(),
                  static_cast<unsigned long long>(sim.scenario().world.seed), frames.size(),
                  samples.size(), double(targets) / std::max<size_t>(samples.size(), 1));
      std::fflush(stdout);
    }
    if (samples.empty()) throw std::runtime_error("depth train: no training images");
    std::vector<sim::DepthDataFrame> val;
    std::unique_ptr<sim::Simulation> val_sim;
    if (!o->validation.empty()) {
      val_sim = std::make_unique<sim::Simulation>(MakeSim(o->validation, o->root, o->lidar));
      sim::DepthDataOptions d;
      d.every = 4.0;
      d.accumulate_s = o->accumulate;
      d.keep_truth = d.keep_images = true;
      val = sim::MakeDepthData(*val_sim, o->net, d);
    }
    const double data_s = Seconds(t0);
    std::printf("data: %zu training images, %zu validation frames in %.1f s\n", samples.size(),
                val.size(), data_s);
    depth::DepthNetwork net(o->net, o->seed);
    std::printf("network: %lld parameters, input %dx%d, output %dx%d%s%s\n",
                static_cast<long long>(net.parameter_count()), o->net.input_width,
                o->net.input_height, net.output_width(), net.output_height(),
                o->net.uncertainty ? ", with its uncertainty" : "",
                o->augment.enabled ? ", augmented" : "");
    std::fflush(stdout);
    std::mt19937_64 rng(o->seed);
    std::vector<size_t> order(samples.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    size_t next = 0;
    double running = 0.0;
    int running_n = 0;
    const auto t1 = Clock::now();
    for (int step = 1; step <= o->steps; ++step) {
      std::vector<const depth::DepthSample*> batch;
      for (int b = 0; b < o->batch; ++b) {
        if (next == order.size()) {
          std::shuffle(order.begin(), order.end(), rng);
          next = 0;
        }
        batch.push_back(&samples[order[next++]]);
      }
      const double lr =
          o->lr * (0.05 + 0.95 * 0.5 * (1.0 + std::cos(M_PI * (step - 1) / std::max(1, o->steps))));
      running += net.TrainStep(batch, lr, true, o->augment);
      ++running_n;
      if (step % o->log_every == 0 || step == o->steps) {
        std::printf("step %d/%d: loss %.4f (lr %.2e, %.0f s)", step, o->steps, running / running_n,
                    lr, Seconds(t1));
        running = 0.0;
        running_n = 0;
        if (!val.empty() && (step % (4 * o->log_every) == 0 || step == o->steps)) {
          std::vector<const depth::DepthSample*> vb;
          for (const auto& f : val)
            for (const auto& s : f.camera) vb.push_back(&s);
          double vloss = 0.0;
          for (size_t i = 0; i < vb.size(); i += 16)
            vloss += net.Loss({vb.begin() + i, vb.begin() + std::min(vb.size(), i + 16)}) *
                     std::min<size_t>(16, vb.size() - i);
          std::printf(", validation loss %.4f", vloss / vb.size());
        }
        std::printf("\n");
        std::fflush(stdout);
      }
      if (step % 1000 == 0 || step == o->steps) {
        if (fs::path(o->out).has_parent_path())
          fs::create_directories(fs::path(o->out).parent_path());
        net.Save(o->out);
      }
    }
    const double train_s = Seconds(t1);
    std::printf("training: %d steps of %d images in %.1f s -> %s (%.2f MB)\n", o->steps, o->batch,
                train_s, o->out.c_str(), fs::file_size(o->out) / 1e6);
    if (!val.empty()) {
      depth::LearnedDepth ld(depth::DepthNetwork::Load(o->out), val_sim->rig());
      const EvalResult r = Evaluate(ld, val, 50.0);
      std::printf("validation (%s, held out): %s; within 20 m: %s\n",
                  val_sim->scenario().name.c_str(), ErrorsLine(r.all).c_str(),
                  ErrorsLine(r.near).c_str());
    }
  });

  // ---- eval
  struct EvalOptions {
    std::string scenario, model = "models/fisheye_depth.pt", root = ".", json, images;
    double every = 2.0, start = 0.0, max_range = 50.0, accumulate = 0.4;
    int threads = 1;
  };
  auto e = std::make_shared<EvalOptions>();
  CLI::App* eval = dep->add_subcommand(
      "eval", "Errors of the depth network against the rendered range on a scenario");
  eval->add_option("--scenario", e->scenario, "Scenario YAML (one no training used)")->required();
  eval->add_option("--model", e->model, "Model file")->capture_default_str();
  eval->add_option("--root", e->root, "Folder the scenario's paths are relative to")
      ->capture_default_str();
  eval->add_option("--every", e->every, "Seconds between frames")->capture_default_str();
  eval->add_option("--start", e->start, "First frame [s]")->capture_default_str();
  eval->add_option("--max-range", e->max_range, "Truth beyond this is left out [m]")
      ->capture_default_str();
  eval->add_option("--threads", e->threads, "Torch threads")->capture_default_str();
  eval->add_option("--accumulate", e->accumulate, "LiDAR scans either side, for the target check")
      ->capture_default_str();
  eval->add_option("--json", e->json, "Write the figures here");
  eval->add_option("--images", e->images,
                   "Write a mosaic per frame here: image, true and predicted inverse range");
  eval->callback([e]() {
    depth::DepthNetwork::SetThreads(e->threads);
    depth::DepthNetwork net = depth::DepthNetwork::Load(e->model);
    const depth::DepthNetworkOptions opts = net.options();
    sim::SimulationOptions so;
    so.imu = false;
    sim::Simulation sim(sim::LoadScenario(e->scenario, e->root), so);
    sim::DepthDataOptions d;
    d.every = e->every;
    d.start = e->start;
    d.keep_truth = d.keep_images = true;
    d.accumulate_s = e->accumulate;
    const std::vector<sim::DepthDataFrame> frames = sim::MakeDepthData(sim, opts, d);
    // The training targets themselves against the truth at their cells' centres: what the
    // LiDAR projection (and the pooling into cells) gets wrong before any network.
    {
      double abs_rel = 0, bias = 0;
      size_t n = 0;
      for (const auto& f : frames)
        for (size_t i = 0; i < f.camera.size(); ++i) {
          const cv::Mat& t = f.camera[i].target;
          for (int v = 0; v < t.rows; ++v)
            for (int u = 0; u < t.cols; ++u) {
              const float r = t.at<float>(v, u);
              if (r <= 0) continue;
              const int x = static_cast<int>((u + 0.5) * f.truth[i].cols / t.cols);
              const int y = static_cast<int>((v + 0.5) * f.truth[i].rows / t.rows);
              const float g = f.truth[i].at<float>(y, x);
              if (!(g > 0 && g <= e->max_range)) continue;
              abs_rel += std::abs(r - g) / g;
              bias += std::log(r / g);
              ++n;
            }
        }
      if (n)
        std::printf(
            "LiDAR targets vs the rendered range at cell centres: AbsRel %.3f, log bias "
            "%+.3f (%zu cells)\n",
            abs_rel / n, bias / n, n);
    }
    depth::LearnedDepth ld(std::move(net), sim.rig());
    const EvalResult r = Evaluate(ld, frames, e->max_range, e->images);
    std::printf("%s: %zu frames x %zu cameras: %s; within 20 m: %s; %.1f ms per camera\n",
                sim.scenario().name.c_str(), frames.size(), sim.rig().cameras.size(),
                ErrorsLine(r.all).c_str(), ErrorsLine(r.near).c_str(), r.ms_per_camera);
    std::printf("  within 10 m: %s\n", ErrorsLine(r.within10).c_str());
    for (int k = 0; k < static_cast<int>(r.bins.size()); ++k)
      std::printf("  %g-%g m: %s\n", kBinEdges[k], kBinEdges[k + 1], ErrorsLine(r.bins[k]).c_str());
    for (size_t i = 0; i < r.per_camera.size(); ++i)
      std::printf("  cam%zu: %s\n", i, ErrorsLine(r.per_camera[i]).c_str());
    double band_pixels = 0;
    for (const auto& b : r.sigma_bands) band_pixels += b.pixels;
    for (int k = 0; k < static_cast<int>(r.sigma_bands.size()); ++k) {
      const auto& b = r.sigma_bands[k];
      if (!b.pixels) continue;
      std::printf(
          "  predicted sigma %g-%g (within 10 m): %.1f %% of pixels, AbsRel %.3f, %.3f within "
          "their sigma\n",
          kSigmaEdges[k], std::min(kSigmaEdges[k + 1], 9.99), 100.0 * b.pixels / band_pixels,
          b.abs_rel / b.pixels, b.covered / b.pixels);
    }
    if (!e->json.empty()) {
      std::ofstream j(e->json);
      auto obj = [](const depth::DepthErrors& x) {
        char b[256];
        std::snprintf(b, sizeof(b),
                      "{\"abs_rel\": %.5f, \"sq_rel\": %.5f, \"rmse\": %.4f, \"log_rmse\": %.5f, "
                      "\"delta1\": %.5f, \"log_bias\": %.5f, \"pixels\": %zu}",
                      x.abs_rel, x.sq_rel, x.rmse, x.log_rmse, x.delta1, x.log_bias, x.pixels);
        return std::string(b);
      };
      j << "{\"scenario\": \"" << sim.scenario().name << "\", \"model\": \"" << e->model
        << "\", \"frames\": " << frames.size() << ", \"ms_per_camera\": " << r.ms_per_camera
        << ",\n \"all\": " << obj(r.all) << ",\n \"within_20m\": " << obj(r.near)
        << ",\n \"within_10m\": " << obj(r.within10) << ",\n \"range_bins\": [";
      for (int k = 0; k < static_cast<int>(r.bins.size()); ++k)
        j << (k ? ", " : "") << "{\"from_m\": " << kBinEdges[k]
          << ", \"to_m\": " << kBinEdges[k + 1] << ", \"errors\": " << obj(r.bins[k]) << "}";
      j << "],\n \"per_camera\": [";
      for (size_t i = 0; i < r.per_camera.size(); ++i) j << (i ? ", " : "") << obj(r.per_camera[i]);
      j << "],\n \"sigma_bands_within_10m\": [";
      for (int k = 0; k < static_cast<int>(r.sigma_bands.size()); ++k) {
        const auto& b = r.sigma_bands[k];
        j << (k ? ", " : "") << "{\"from\": " << kSigmaEdges[k]
          << ", \"to\": " << std::min(kSigmaEdges[k + 1], 1e3) << ", \"pixels\": " << b.pixels
          << ", \"abs_rel\": " << (b.pixels ? b.abs_rel / b.pixels : 0.0)
          << ", \"within_sigma\": " << (b.pixels ? b.covered / b.pixels : 0.0) << "}";
      }
      j << "]}\n";
    }
  });

  // ---- infer
  struct InferOptions {
    std::string dataset, scenario, model = "models/fisheye_depth.pt", root = ".", out;
    double every = 1.0;
    int threads = 1;
  };
  auto in = std::make_shared<InferOptions>();
  CLI::App* infer = dep->add_subcommand(
      "infer", "Dense inverse-depth maps per camera (16-bit PNG, 1e-4 / m, and a preview)");
  auto* src = infer->add_option_group("input");
  src->add_option("--dataset", in->dataset, "EuRoC/ASL folder");
  src->add_option("--scenario", in->scenario, "Scenario YAML, rendered in memory");
  src->require_option(1);
  infer->add_option("--model", in->model, "Model file")->capture_default_str();
  infer->add_option("--root", in->root, "Folder the scenario's paths are relative to")
      ->capture_default_str();
  infer->add_option("--every", in->every, "Seconds between frames (scenario)")
      ->capture_default_str();
  infer->add_option("--threads", in->threads, "Torch threads")->capture_default_str();
  infer->add_option("--out", in->out, "Output folder: depth{i}/<t_ns>.png")->required();
  infer->callback([in]() {
    depth::DepthNetwork::SetThreads(in->threads);
    depth::DepthNetwork net = depth::DepthNetwork::Load(in->model);
    size_t written = 0;
    auto write = [&](const std::vector<cv::Mat>& ranges, int64_t t_ns) {
      for (size_t i = 0; i < ranges.size(); ++i) {
        if (ranges[i].empty()) continue;
        const fs::path dir = fs::path(in->out) / ("depth" + std::to_string(i));
        fs::create_directories(dir);
        WriteInverseDepth(ranges[i], (dir / std::to_string(t_ns)).string());
        ++written;
      }
    };
    double ms = 0.0;
    if (!in->dataset.empty()) {
      const EurocDataset ds = LoadEurocDataset(in->dataset);
      depth::LearnedDepth ld(std::move(net), ds.rig);
      for (size_t c = 0; c < ds.cameras.size(); ++c) {
        for (size_t k = 0; k < ds.cameras[c].frames.size(); ++k) {
          std::vector<cv::Mat> images(c + 1);
          try {
            images[c] = ds.LoadImage(c, k);
          } catch (const std::exception& ex) {
            std::fprintf(stderr, "warning: %s (skipped)\n", ex.what());
          }
          if (images[c].empty()) continue;
          write(ld.Infer(images), ds.cameras[c].frames[k].first);
        }
      }
      ms = ld.ms_per_camera();
    } else {
      sim::SimulationOptions so;
      so.imu = false;
      sim::Simulation sim(sim::LoadScenario(in->scenario, in->root), so);
      depth::LearnedDepth ld(std::move(net), sim.rig());
      for (double t = 0.0; t <= sim.duration(); t += in->every) {
        std::vector<cv::Mat> images;
        for (const render::CameraFrame& f : sim.RenderFrame(t)) images.push_back(f.gray);
        write(ld.Infer(images), sim.ToNs(t));
      }
      ms = ld.ms_per_camera();
    }
    std::printf("wrote %zu inverse-depth maps to %s (%.1f ms per camera image)\n", written,
                in->out.c_str(), ms);
  });

  // ---- info
  auto info_path = std::make_shared<std::string>("models/fisheye_depth.pt");
  CLI::App* info = dep->add_subcommand("info", "Print what a depth model file holds");
  info->add_option("--model", *info_path, "Model file")->capture_default_str();
  info->callback([info_path]() {
    const depth::DepthNetwork net = depth::DepthNetwork::Load(*info_path);
    const depth::DepthNetworkOptions& x = net.options();
    std::printf(
        "%s: %lld parameters, input %dx%d, output %dx%d, channels %d, range %.2f-%.1f m, %s\n",
        info_path->c_str(), static_cast<long long>(net.parameter_count()), x.input_width,
        x.input_height, net.output_width(), net.output_height(), x.channels, x.min_range,
        x.max_range, x.uncertainty ? "with an uncertainty output" : "range only");
  });
}

}  // namespace mfvins::app
