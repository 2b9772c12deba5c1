#include "sim/faults.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "mfvins/io/config_error.h"

namespace mfvins::sim {
namespace {

template <typename E>
E ParseKind(const std::string& s, const std::vector<std::pair<std::string, E>>& names,
            const std::string& file, const std::string& key) {
  std::string all;
  for (const auto& [n, k] : names) {
    if (n == s) return k;
    all += (all.empty() ? "" : ", ") + n;
  }
  throw ConfigError(file, key, "unknown kind '" + s + "' (expected " + all + ")");
}

const std::vector<std::pair<std::string, CameraFault::Kind>> kCameraKinds = {
    {"black", CameraFault::Kind::kBlack},
    {"frozen", CameraFault::Kind::kFrozen},
    {"drop", CameraFault::Kind::kDrop},
    {"cover", CameraFault::Kind::kCover},
    {"exposure", CameraFault::Kind::kExposure}};
const std::vector<std::pair<std::string, ImuFault::Kind>> kImuKinds = {
    {"gap", ImuFault::Kind::kGap},
    {"duplicate", ImuFault::Kind::kDuplicate},
    {"out_of_order", ImuFault::Kind::kOutOfOrder},
    {"saturation", ImuFault::Kind::kSaturation},
    {"nan", ImuFault::Kind::kNan}};

void CheckKeys(const YAML::Node& n, const std::vector<std::string>& known, const std::string& file,
               const std::string& prefix) {
  if (!n.IsMap()) throw ConfigError(file, prefix, "expected a mapping");
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (std::find(known.begin(), known.end(), k) == known.end())
      throw ConfigError(file, prefix + k, "unknown key");
  }
}

template <typename T>
T Read(const YAML::Node& n, const std::string& key, T fallback, const std::string& file,
       const std::string& prefix) {
  if (!n[key]) return fallback;
  try {
    return n[key].as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(file, prefix + key, "has the wrong type");
  }
}

bool In(double t, double from, double to) { return t >= from && t < to; }

}  // namespace

std::string CameraFaultName(CameraFault::Kind k) {
  for (const auto& [n, kind] : kCameraKinds)
    if (kind == k) return n;
  return "?";
}
std::string ImuFaultName(ImuFault::Kind k) {
  for (const auto& [n, kind] : kImuKinds)
    if (kind == k) return n;
  return "?";
}

FaultPlan ParseFaults(const YAML::Node& node, const std::string& file) {
  FaultPlan plan;
  CheckKeys(node, {"cameras", "imu"}, file, "faults/");
  if (node["cameras"]) {
    for (size_t i = 0; i < node["cameras"].size(); ++i) {
      const YAML::Node n = node["cameras"][i];
      const std::string p = "faults/cameras[" + std::to_string(i) + "]/";
      CheckKeys(n, {"camera", "kind", "from", "to", "gain"}, file, p);
      CameraFault f;
      f.kind = ParseKind(Read<std::string>(n, "kind", "", file, p), kCameraKinds, file, p + "kind");
      f.camera = Read<int>(n, "camera", 0, file, p);
      f.from = Read<double>(n, "from", 0.0, file, p);
      f.to = Read<double>(n, "to", 0.0, file, p);
      f.gain = Read<double>(n, "gain", f.gain, file, p);
      if (!(f.to > f.from)) throw ConfigError(file, p + "to", "must be after 'from'");
      if (f.camera < -1)
        throw ConfigError(file, p + "camera", "must be -1 (all) or a camera index");
      plan.cameras.push_back(f);
    }
  }
  if (node["imu"]) {
    for (size_t i = 0; i < node["imu"].size(); ++i) {
      const YAML::Node n = node["imu"][i];
      const std::string p = "faults/imu[" + std::to_string(i) + "]/";
      CheckKeys(n, {"kind", "from", "to", "accel_range", "gyro_range"}, file, p);
      ImuFault f;
      f.kind = ParseKind(Read<std::string>(n, "kind", "", file, p), kImuKinds, file, p + "kind");
      f.from = Read<double>(n, "from", 0.0, file, p);
      f.to = Read<double>(n, "to", 0.0, file, p);
      f.accel_range = Read<double>(n, "accel_range", f.accel_range, file, p);
      f.gyro_range = Read<double>(n, "gyro_range", f.gyro_range, file, p);
      if (!(f.to > f.from)) throw ConfigError(file, p + "to", "must be after 'from'");
      plan.imu.push_back(f);
    }
  }
  return plan;
}

double FaultInjector::Seconds(int64_t t_ns) {
  if (!t0_ns_) t0_ns_ = t_ns;
  return (t_ns - *t0_ns_) * 1e-9;
}

std::vector<ImuSample> FaultInjector::Imu(const ImuSample& in) {
  const double t = Seconds(in.t_ns);
  ImuSample s = in;
  bool duplicate = false, swap = false;
  for (const ImuFault& f : plan_.imu) {
    if (!In(t, f.from, f.to)) continue;
    switch (f.kind) {
      case ImuFault::Kind::kGap:
        ++injected_["imu_gap"];
        return Flush();
      case ImuFault::Kind::kDuplicate:
        duplicate = true;
        break;
      case ImuFault::Kind::kOutOfOrder:
        swap = true;
        break;
      case ImuFault::Kind::kSaturation:
        // A shock beyond the sensor's range: every axis reads its limit.
        ++injected_["imu_saturation"];
        for (int a = 0; a < 3; ++a) {
          s.accel[a] = std::copysign(f.accel_range, s.accel[a] + 1e-9);
          s.gyro[a] = std::copysign(f.gyro_range, s.gyro[a] + 1e-9);
        }
        break;
      case ImuFault::Kind::kNan:
        ++injected_["imu_nan"];
        s.accel.x() = std::numeric_limits<double>::quiet_NaN();
        break;
    }
  }
  std::vector<ImuSample> out;
  if (swap && !held_) {  // hold this one, emit it after the next
    held_ = s;
    ++injected_["imu_out_of_order"];
    return out;
  }
  out.push_back(s);
  if (held_) {
    out.push_back(*held_);
    held_.reset();
  }
  if (duplicate) {
    out.push_back(s);
    ++injected_["imu_duplicate"];
  }
  return out;
}

std::vector<ImuSample> FaultInjector::Flush() {
  std::vector<ImuSample> out;
  if (held_) out.push_back(*held_);
  held_.reset();
  return out;
}

bool FaultInjector::Frame(FrameBundle& b) {
  const double t = Seconds(b.t_ns);
  bool keep = true;
  for (size_t c = 0; c < b.images.size(); ++c) {
    cv::Mat& img = b.images[c];
    bool faulted = false;
    for (const CameraFault& f : plan_.cameras) {
      if (!In(t, f.from, f.to) || (f.camera != -1 && f.camera != static_cast<int>(c))) continue;
      faulted = true;
      const std::string name = CameraFaultName(f.kind);
      if (img.empty()) continue;
      switch (f.kind) {
        case CameraFault::Kind::kBlack:
          img = cv::Mat::zeros(img.size(), img.type());
          break;
        case CameraFault::Kind::kFrozen:
          if (last_good_.count(static_cast<int>(c))) img = last_good_[static_cast<int>(c)].clone();
          break;
        case CameraFault::Kind::kDrop:
          if (f.camera == -1) keep = false;
          img = cv::Mat();
          if (!b.depth.empty() && c < b.depth.size()) b.depth[c] = cv::Mat();
          break;
        case CameraFault::Kind::kCover: {
          // Something a few centimetres from the lens: far out of focus and barely lit, so
          // nearly uniform; the sensor's read noise stays.
          cv::Mat blurred, noise(img.size(), CV_32F);
          cv::GaussianBlur(img, blurred, cv::Size(0, 0), 60.0);
          blurred.convertTo(blurred, CV_32F, 0.15, 6.0);
          cv::RNG rng(static_cast<uint64_t>(b.t_ns) + c);
          rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.5);
          cv::Mat(blurred + noise).convertTo(img, img.type());
          break;
        }
        case CameraFault::Kind::kExposure:
          img.convertTo(img, img.type(), f.gain);
          break;
      }
      ++injected_[name];
    }
    if (!faulted && !img.empty()) last_good_[static_cast<int>(c)] = img;
  }
  if (!keep) ++injected_["bundle_dropped"];
  return keep;
}

std::optional<SensorEvent> FaultInjectingStream::Next() {
  while (ready_.empty()) {
    if (done_) return std::nullopt;
    std::optional<SensorEvent> e = inner_.Next();
    if (!e) {
      done_ = true;
      for (const ImuSample& s : injector_.Flush()) {
        SensorEvent x;
        x.imu = s;
        ready_.push_back(x);
      }
      continue;
    }
    if (e->type == SensorEvent::Type::kImu) {
      for (const ImuSample& s : injector_.Imu(e->imu)) {
        SensorEvent x;
        x.imu = s;
        ready_.push_back(x);
      }
    } else if (injector_.Frame(e->frame)) {
      ready_.push_back(std::move(*e));
    }
  }
  SensorEvent e = std::move(ready_.front());
  ready_.erase(ready_.begin());
  return e;
}

}  // namespace mfvins::sim
