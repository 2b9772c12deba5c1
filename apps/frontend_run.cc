#include "apps/frontend_run.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "mfvins/frontend/frontend_debug.h"

namespace mfvins::app {

FrontendRun RunFrontend(SensorStream& stream, const FrontendOptions& options,
                        const std::string& debug_frames, const char* progress_tag,
                        const FrontendFrameCallback& on_frame) {
  namespace fs = std::filesystem;
  if (!debug_frames.empty()) fs::create_directories(debug_frames);
  Frontend frontend(stream.rig(), options);
  std::vector<ImuSample> imu;
  const auto t0 = std::chrono::steady_clock::now();
  int frames = 0;
  while (auto e = stream.Next()) {
    if (e->type == SensorEvent::Type::kImu) {
      imu.push_back(e->imu);
      continue;
    }
    const FeatureFrame ff = frontend.Process(e->frame, imu);
    ++frames;
    if (on_frame) on_frame(e->frame, ff);
    if (!debug_frames.empty()) {
      char name[64];
      std::snprintf(name, sizeof(name), "%06d.png", frames);
      cv::imwrite((fs::path(debug_frames) / name).string(),
                  DrawFrontendMosaic(e->frame.images, ff));
    }
    if (frames % 100 == 0) std::fprintf(stderr, "[%s] %d frames\n", progress_tag, frames);
  }
  FrontendRun run;
  run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.metrics = frontend.Metrics();
  return run;
}

}  // namespace mfvins::app
