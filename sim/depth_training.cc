#include "sim/depth_training.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace mfvins::sim {

std::vector<DepthDataFrame> MakeDepthData(Simulation& sim, const depth::DepthNetworkOptions& net,
                                          const DepthDataOptions& o) {
  const CameraRig& rig = sim.rig();
  std::vector<std::unique_ptr<CameraModel>> models;
  std::vector<depth::DepthInputMaker> makers;
  for (const CameraCalibration& c : rig.cameras) {
    models.push_back(MakeCameraModel(c));
    makers.emplace_back(*models.back(), net);
  }
  const double period = 1.0 / sim.lidar().rate_hz;
  const double duration = sim.duration();
  // World points of each LiDAR scan, cached by scan index (consecutive frames share scans).
  std::map<long, std::vector<Vec3>> scans;
  auto scan_world = [&](long k) -> const std::vector<Vec3>& {
    auto it = scans.find(k);
    if (it != scans.end()) return it->second;
    const double t = k * period;
    const LidarScan s = sim.ScanLidar(t);
    const SE3 T_w_l = sim.trajectory().Pose(t) * sim.lidar().T_b_l;
    std::vector<Vec3> pts;
    pts.reserve(s.points.size());
    for (const Eigen::Vector4f& p : s.points) pts.push_back(T_w_l * p.head<3>().cast<double>());
    return scans.emplace(k, std::move(pts)).first->second;
  };
  std::vector<DepthDataFrame> out;
  for (double t = o.start; t <= duration; t += o.every) {
    DepthDataFrame f;
    f.t = t;
    const std::vector<render::CameraFrame> frames = sim.RenderFrame(t);
    const long k0 = std::max(0L, static_cast<long>(std::ceil((t - o.accumulate_s) / period)));
    const long k1 = static_cast<long>(std::floor(std::min(duration, t + o.accumulate_s) / period));
    for (long k = k0 - 1; k >= 0 && scans.count(k); --k) scans.erase(k);  // no longer needed
    for (size_t i = 0; i < rig.cameras.size(); ++i) {
      const double t_imu = t + rig.cameras[i].timeshift_cam_imu;
      const SE3 T_c_w = (sim.trajectory().Pose(t_imu) * rig.cameras[i].T_b_c()).Inverse();
      std::vector<Vec3> pc;
      const long centre = std::lround(t / period), stride = std::max(1, o.scan_stride);
      for (long k = k0; k <= k1; ++k) {
        if ((k - centre) % stride != 0) continue;
        for (const Vec3& p : scan_world(k)) pc.push_back(T_c_w * p);
      }
      depth::DepthSample s;
      s.input = makers[i].Make(frames[i].gray);
      s.target = depth::MakeSparseTarget(*models[i], pc, net.input_width / 2, net.input_height / 2,
                                         net.min_range, net.max_range);
      f.camera.push_back(std::move(s));
      if (o.keep_truth) f.truth.push_back(frames[i].range);
      if (o.keep_images) f.images.push_back(frames[i].gray);
    }
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace mfvins::sim
