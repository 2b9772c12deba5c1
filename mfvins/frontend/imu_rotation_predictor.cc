#include "mfvins/frontend/imu_rotation_predictor.h"

#include <algorithm>

namespace mfvins {

Mat3 IntegrateGyro(const std::vector<ImuSample>& imu, int64_t t0, int64_t t1, const Vec3& bg) {
  if (imu.size() < 2 || t1 <= t0) return Mat3::Identity();
  auto gyro_at = [&](int64_t t) {
    auto it = std::lower_bound(imu.begin(), imu.end(), t,
                               [](const ImuSample& s, int64_t v) { return s.t_ns < v; });
    if (it == imu.begin()) return it->gyro;
    if (it == imu.end()) return imu.back().gyro;
    const ImuSample& b = *it;
    const ImuSample& a = *(it - 1);
    const double w = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
    return Vec3((1 - w) * a.gyro + w * b.gyro);
  };
  // Knots: t0, every sample strictly inside, t1.
  std::vector<std::pair<int64_t, Vec3>> knots{{t0, gyro_at(t0)}};
  for (const ImuSample& s : imu)
    if (s.t_ns > t0 && s.t_ns < t1) knots.emplace_back(s.t_ns, s.gyro);
  knots.emplace_back(t1, gyro_at(t1));
  Quat q = Quat::Identity();
  for (size_t i = 0; i + 1 < knots.size(); ++i) {
    const double dt = (knots[i + 1].first - knots[i].first) * 1e-9;
    q = q * ExpQuat(0.5 * dt * (knots[i].second + knots[i + 1].second) - dt * bg);
  }
  return q.normalized().toRotationMatrix();
}

std::vector<Vec2> PredictPixels(const CameraModel& camera, const std::vector<Vec2>& points,
                                const Mat3& R_ck_ck1) {
  std::vector<Vec2> out;
  out.reserve(points.size());
  const Mat3 R_ck1_ck = R_ck_ck1.transpose();
  for (const Vec2& p : points) {
    const auto f = camera.Unproject(p);
    const auto q = f ? camera.Project(R_ck1_ck * *f) : std::nullopt;
    out.push_back(q ? *q : p);
  }
  return out;
}

}  // namespace mfvins
