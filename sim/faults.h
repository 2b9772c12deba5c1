#pragma once
// Faults a real rig shows, injected on the way out of the simulator (the `faults:` section of
// a scenario, applied by `mfvins sim` to the files it writes and by FaultInjectingStream to
// any SensorStream, so a clean cached dataset can be replayed with faults):
//
//   faults:
//     cameras:                       # times [s] from the start of the sequence
//       - {camera: 0, kind: black, from: 10, to: 14}
//       - {camera: 1, kind: frozen, from: 12, to: 16}     # repeats the last frame before
//       - {camera: 2, kind: drop, from: 8, to: 9}         # camera -1: the whole bundle
//       - {camera: 3, kind: cover, from: 15, to: 20}      # lens covered: near, dim, blurred
//       - {camera: 0, kind: exposure, from: 18, to: 22, gain: 2.5}
//     imu:
//       - {kind: gap, from: 12.0, to: 12.2}               # samples missing
//       - {kind: duplicate, from: 5, to: 6}               # every sample sent twice
//       - {kind: out_of_order, from: 7, to: 8}            # neighbours swapped
//       - {kind: saturation, from: 9, to: 9.3}            # a shock: readings clip at the range
//       - {kind: nan, from: 10, to: 10.01}                # non-finite readings

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mfvins/io/sensor_stream.h"

namespace YAML {
class Node;
}

namespace mfvins::sim {

struct CameraFault {
  enum class Kind { kBlack, kFrozen, kDrop, kCover, kExposure };
  Kind kind = Kind::kBlack;
  int camera = 0;  // -1: every camera (drop: the whole bundle)
  double from = 0.0, to = 0.0;
  double gain = 2.5;  // exposure
};

struct ImuFault {
  enum class Kind { kGap, kDuplicate, kOutOfOrder, kSaturation, kNan };
  Kind kind = Kind::kGap;
  double from = 0.0, to = 0.0;
  double accel_range = 200.0;  // [m/s^2] saturation clips here (the MTi-100's range)
  double gyro_range = 7.85;    // [rad/s] (450 deg/s)
};

struct FaultPlan {
  std::vector<CameraFault> cameras;
  std::vector<ImuFault> imu;
  bool empty() const { return cameras.empty() && imu.empty(); }
};

// `faults` node of a scenario; errors name the file and key.
FaultPlan ParseFaults(const YAML::Node& node, const std::string& file);
std::string CameraFaultName(CameraFault::Kind kind);
std::string ImuFaultName(ImuFault::Kind kind);

// Applies a plan to samples and frames in time order; t = 0 is the first stamp it sees.
class FaultInjector {
 public:
  explicit FaultInjector(FaultPlan plan) : plan_(std::move(plan)) {}
  // The samples to emit for one true sample (none, one, or two; an out-of-order pair is
  // emitted swapped, so a sample may come out one call late). Flush() returns a held one.
  std::vector<ImuSample> Imu(const ImuSample& s);
  std::vector<ImuSample> Flush();
  // Changes a bundle in place; false: drop the whole bundle.
  bool Frame(FrameBundle& f);
  // What was injected: "black", "imu_gap", ... -> frames or samples affected.
  const std::map<std::string, int>& injected() const { return injected_; }

 private:
  double Seconds(int64_t t_ns);
  FaultPlan plan_;
  std::optional<int64_t> t0_ns_;
  std::optional<ImuSample> held_;
  std::map<int, cv::Mat> last_good_;  // per camera, for frozen frames
  std::map<std::string, int> injected_;
};

// Any stream with a plan applied.
class FaultInjectingStream : public SensorStream {
 public:
  FaultInjectingStream(SensorStream& inner, FaultPlan plan)
      : inner_(inner), injector_(std::move(plan)) {}
  std::optional<SensorEvent> Next() override;
  const CameraRig& rig() const override { return inner_.rig(); }
  const ImuCalibration& imu_calibration() const override { return inner_.imu_calibration(); }
  const FaultInjector& injector() const { return injector_; }

 private:
  SensorStream& inner_;
  FaultInjector injector_;
  std::vector<SensorEvent> ready_;  // emitted in order, front first
  bool done_ = false;
};

}  // namespace mfvins::sim
