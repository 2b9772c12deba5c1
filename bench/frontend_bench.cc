// Detection cost per camera on rendered 640x360 fisheye frames (paper Table 3): grid FAST
// against Shi-Tomasi (VINS-Mono) and Harris, same frames, same lens mask, same budget.
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "mfvins/frontend/fast9.h"
#include "mfvins/frontend/feature_detector.h"
#include "mfvins/frontend/feature_tracker.h"
#include "sim/simulation.h"

namespace mfvins {
namespace {

struct Frames {
  Frames() {
    sim::SimulationOptions so;
    so.imu = false;
    sim::Simulation sim(sim::LoadScenario(MFVINS_BENCH_SOURCE_DIR "/scenarios/driving_case1.yaml",
                                          MFVINS_BENCH_SOURCE_DIR),
                        so);
    for (double t : {5.0, 25.0, 45.0, 65.0, 85.0}) {
      for (auto& f : sim.RenderFrame(t)) images.push_back(f.gray);
    }
    // The frontend's detection mask: inside the lens, away from the border.
    mask = cv::Mat(images[0].size(), CV_8U, cv::Scalar(0));
    const auto model = MakeCameraModel(sim.rig().cameras[0]);
    for (int v = 8; v < mask.rows - 8; ++v)
      for (int u = 8; u < mask.cols - 8; ++u) {
        const auto b = model->Unproject(Vec2(u, v));
        if (b && IncidenceAngle(*b) < (91.5 - 1.0) * M_PI / 180.0) mask.at<uchar>(v, u) = 255;
      }
    // Ten consecutive frames through the frontend; after each, what the detector gets.
    FrontendOptions fo;
    Frontend frontend(sim.rig(), fo);
    rig = sim.rig();
    for (int k = 0; k < 10; ++k) {
      const double t = 20.0 + 0.05 * k;
      FrameBundle b;
      b.t_ns = sim.ToNs(t);
      for (auto& f : sim.RenderFrame(t)) b.images.push_back(f.gray);
      bundles.push_back(b);
      const FeatureFrame out = frontend.Process(b, {});
      if (k == 0) continue;
      for (size_t c = 0; c < b.images.size(); ++c) {
        std::vector<cv::Point2f> existing;
        cv::Mat m = mask.clone();
        for (const auto& o : out.features) {
          if (o.camera != static_cast<int>(c) || o.track_length < 2) continue;
          existing.emplace_back(o.px.x(), o.px.y());
          cv::circle(m, cv::Point(static_cast<int>(o.px.x()), static_cast<int>(o.px.y())),
                     static_cast<int>(fo.mask_radius), cv::Scalar(0), -1);
        }
        tracking_images.push_back(b.images[c]);
        tracking_masks.push_back(m);
        tracking_existing.push_back(existing);
      }
    }
  }
  std::vector<cv::Mat> images;
  cv::Mat mask;
  CameraRig rig;
  std::vector<FrameBundle> bundles;  // ten consecutive frames of the four cameras
  // Steady tracking: images with the frontend's live tracks and its mask around them.
  std::vector<cv::Mat> tracking_images, tracking_masks;
  std::vector<std::vector<cv::Point2f>> tracking_existing;
};

const Frames& TheFrames() {
  static const Frames f;
  return f;
}

void Detect(benchmark::State& state, DetectorType type) {
  const Frames& f = TheFrames();
  DetectorOptions o;
  o.type = type;
  const auto detector = MakeFeatureDetector(o);
  size_t i = 0, corners = 0;
  for (auto _ : state) {
    std::vector<cv::Point2f> out;
    detector->Detect(f.images[i], f.mask, {}, 150, &out);
    corners += out.size();
    benchmark::DoNotOptimize(out.data());
    i = (i + 1) % f.images.size();
  }
  state.counters["corners"] = static_cast<double>(corners) / state.iterations();
}

void BM_DetectGridFast(benchmark::State& s) { Detect(s, DetectorType::kGridFast); }
void BM_DetectShiTomasi(benchmark::State& s) { Detect(s, DetectorType::kShiTomasi); }
void BM_DetectHarris(benchmark::State& s) { Detect(s, DetectorType::kHarris); }
BENCHMARK(BM_DetectGridFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectShiTomasi)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectHarris)->Unit(benchmark::kMillisecond);

// FAST-9 alone on the whole frames: the frontend's vector kernel and cv::FAST (the same corners).
void BM_Fast9Kernel(benchmark::State& state) {
  const auto kernel = static_cast<Fast9Kernel>(state.range(0));
  state.SetLabel(Fast9KernelName(kernel));
  if (!Fast9KernelAvailable(kernel)) {
    state.SkipWithError("not available on this CPU");
    return;
  }
  const Frames& f = TheFrames();
  size_t i = 0;
  std::vector<cv::KeyPoint> kps;
  size_t corners = 0;
  for (auto _ : state) {
    DetectFast9(f.images[i], 20, &kps, kernel);
    corners += kps.size();
    benchmark::DoNotOptimize(kps.data());
    i = (i + 1) % f.images.size();
  }
  state.counters["corners"] = static_cast<double>(corners) / state.iterations();
}
BENCHMARK(BM_Fast9Kernel)
    ->Arg(static_cast<int>(Fast9Kernel::kAvx2))
    ->Arg(static_cast<int>(Fast9Kernel::kAvx512))
    ->Arg(static_cast<int>(Fast9Kernel::kOpenCv))
    ->Unit(benchmark::kMillisecond);

// Detection as the frontend does it every frame: topping up around live tracks.
void DetectWhileTracking(benchmark::State& state, DetectorType type) {
  const Frames& f = TheFrames();
  DetectorOptions o;
  o.type = type;
  const auto detector = MakeFeatureDetector(o);
  size_t i = 0, corners = 0, tracks = 0;
  for (auto _ : state) {
    std::vector<cv::Point2f> out;
    detector->Detect(f.tracking_images[i], f.tracking_masks[i], f.tracking_existing[i], 150, &out);
    corners += out.size();
    tracks += f.tracking_existing[i].size();
    benchmark::DoNotOptimize(out.data());
    i = (i + 1) % f.tracking_images.size();
  }
  state.counters["new_corners"] = static_cast<double>(corners) / state.iterations();
  state.counters["live_tracks"] = static_cast<double>(tracks) / state.iterations();
}
void BM_TrackingGridFast(benchmark::State& s) { DetectWhileTracking(s, DetectorType::kGridFast); }
void BM_TrackingShiTomasi(benchmark::State& s) { DetectWhileTracking(s, DetectorType::kShiTomasi); }
void BM_TrackingHarris(benchmark::State& s) { DetectWhileTracking(s, DetectorType::kHarris); }
BENCHMARK(BM_TrackingGridFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackingShiTomasi)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackingHarris)->Unit(benchmark::kMillisecond);

// The whole frontend, cameras one after another: a fresh start (detection on every camera),
// then nine frames of tracking (IMU-free prediction, LK forward and backward, RANSAC on
// bearings, topping up). Time per iteration is ten frames of four cameras.
void BM_FrontendTenFrames(benchmark::State& state) {
  const Frames& f = TheFrames();
  FrontendOptions fo;
  fo.parallel = false;
  size_t features = 0;
  for (auto _ : state) {
    state.PauseTiming();  // the constructor's lens masks are a one-time cost
    Frontend frontend(f.rig, fo);
    state.ResumeTiming();
    for (const FrameBundle& b : f.bundles) features += frontend.Process(b, {}).features.size();
  }
  state.counters["features_per_frame"] =
      static_cast<double>(features) / (state.iterations() * f.bundles.size());
}
BENCHMARK(BM_FrontendTenFrames)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mfvins

// One thread per camera, as in `mfvins` (which sets OpenCV to one thread and runs the cameras in
// parallel), so the ratio compares one core with one core whatever OpenCV's build would thread.
// (On the 2-core AMD host the figures were the same either way: Shi-Tomasi ran on one thread.)
int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
