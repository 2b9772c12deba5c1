#pragma once
// The frontend driven over a sensor stream (shared by `mfvins track` and `mfvins bench`):
// IMU samples are collected, every frame goes through the frontend, and, when a folder is
// given, each frame's debugging mosaic is written there.

#include <functional>
#include <string>

#include "mfvins/frontend/feature_tracker.h"
#include "mfvins/io/sensor_stream.h"

namespace mfvins::app {

struct FrontendRun {
  FrontendMetrics metrics;
  double wall_seconds = 0.0;
};

// `on_frame`, when set, sees every frame with the frontend's output.
using FrontendFrameCallback = std::function<void(const FrameBundle&, const FeatureFrame&)>;
FrontendRun RunFrontend(SensorStream& stream, const FrontendOptions& options,
                        const std::string& debug_frames = "", const char* progress_tag = "track",
                        const FrontendFrameCallback& on_frame = nullptr);

}  // namespace mfvins::app
