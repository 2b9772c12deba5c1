#include "mfvins/eval/trajectory_eval.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "mfvins/io/config_error.h"

namespace mfvins {

AlignMode ParseAlignMode(const std::string& name) {
  if (name == "se3") return AlignMode::kSe3;
  if (name == "posyaw") return AlignMode::kPosYaw;
  if (name == "sim3") return AlignMode::kSim3;
  if (name == "none") return AlignMode::kNone;
  throw std::invalid_argument("unknown alignment '" + name + "' (se3, posyaw, sim3, none)");
}

std::string AlignModeName(AlignMode m) {
  switch (m) {
    case AlignMode::kSe3:
      return "se3";
    case AlignMode::kPosYaw:
      return "posyaw";
    case AlignMode::kSim3:
      return "sim3";
    default:
      return "none";
  }
}

namespace {

std::vector<double> Numbers(const std::string& line, char sep) {
  std::vector<double> v;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, sep)) {
    if (cell.find_first_not_of(" \t\r") == std::string::npos) continue;
    size_t used = 0;
    v.push_back(std::stod(cell, &used));
  }
  return v;
}

// Calls f(line, line_number) for every non-empty, non-comment line of a text file.
template <typename F>
void ForEachDataLine(const std::string& path, F&& f) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open file");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos)
      continue;
    f(line, n);
  }
}

}  // namespace

std::vector<StampedPose> ReadTumTrajectory(const std::string& path) {
  std::vector<StampedPose> out;
  ForEachDataLine(path, [&](std::string line, int n) {
    std::vector<double> v;
    try {
      std::replace(line.begin(), line.end(), ',', ' ');
      std::stringstream ss(line);
      double x;
      while (ss >> x) v.push_back(x);
      if (!ss.eof()) throw std::invalid_argument("text");
    } catch (const std::exception&) {
      v.clear();
    }
    if (v.size() != 8)
      throw ConfigError(path, "", "line " + std::to_string(n) + ": expected t x y z qx qy qz qw");
    const Quat q(v[7], v[4], v[5], v[6]);  // TUM order x y z w
    if (std::abs(q.norm() - 1.0) > 1e-3)
      throw ConfigError(path, "", "line " + std::to_string(n) + ": quaternion not unit");
    if (!out.empty() && v[0] <= out.back().t) {
      throw ConfigError(path, "", "line " + std::to_string(n) + ": timestamps do not increase");
    }
    out.push_back({v[0], SE3(q, Vec3(v[1], v[2], v[3]))});
  });
  return out;
}

namespace {

void WriteTumLine(std::FILE* f, const StampedPose& p) {
  const Quat& q = p.T_w_b.rotation();
  const Vec3& t = p.T_w_b.translation();
  std::fprintf(f, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", p.t, t.x(), t.y(), t.z(), q.x(),
               q.y(), q.z(), q.w());
}

constexpr const char* kTumHeader = "# t x y z qx qy qz qw\n";

}  // namespace

void WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw ConfigError(path, "", "cannot write file");
  std::fputs(kTumHeader, f);
  for (const auto& p : poses) WriteTumLine(f, p);
  std::fclose(f);
}

TumTrajectoryWriter::TumTrajectoryWriter(const std::string& path)
    : path_(path), file_(std::fopen(path.c_str(), "w")) {
  if (!file_) throw ConfigError(path, "", "cannot write file");
  std::fputs(kTumHeader, file_);
  std::fflush(file_);
}

TumTrajectoryWriter::~TumTrajectoryWriter() {
  if (file_) std::fclose(file_);
}

void TumTrajectoryWriter::Append(const std::vector<StampedPose>& poses) {
  if (poses.size() <= written_) return;
  for (; written_ < poses.size(); ++written_) WriteTumLine(file_, poses[written_]);
  if (std::fflush(file_) != 0) throw ConfigError(path_, "", "cannot write file");
}

std::vector<StampedPose> ReadEurocGroundTruth(const std::string& path) {
  std::vector<StampedPose> out;
  ForEachDataLine(path, [&](const std::string& line, int n) {
    const size_t comma = line.find(',');
    std::vector<double> v;
    long long ns = 0;
    try {
      ns = std::stoll(line.substr(0, comma));
      v = Numbers(line.substr(comma + 1), ',');
    } catch (const std::exception&) {
      v.clear();
    }
    if (comma == std::string::npos || v.size() < 7) {
      throw ConfigError(path, "",
                        "line " + std::to_string(n) + ": expected t_ns, p (3), q w x y z");
    }
    out.push_back({ns * 1e-9, SE3(Quat(v[3], v[4], v[5], v[6]), Vec3(v[0], v[1], v[2]))});
  });
  return out;
}

std::vector<StampedPose> ReadTrajectory(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open file");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    // EuRoC rows start with an integer nanosecond stamp followed by a comma.
    const size_t comma = line.find(',');
    if (comma != std::string::npos && line.substr(0, comma).find('.') == std::string::npos &&
        comma > 15) {
      return ReadEurocGroundTruth(path);
    }
    break;
  }
  return ReadTumTrajectory(path);
}

std::optional<SE3> InterpolatePose(const std::vector<StampedPose>& gt, double t, double max_gap) {
  if (gt.empty() || t < gt.front().t - 1e-9 || t > gt.back().t + 1e-9) return std::nullopt;
  auto it = std::lower_bound(gt.begin(), gt.end(), t,
                             [](const StampedPose& p, double v) { return p.t < v; });
  if (it == gt.end()) it = gt.end() - 1;
  if (std::abs(it->t - t) < 1e-9) return it->T_w_b;
  if (it == gt.begin()) return it->T_w_b;
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  if (b.t - a.t > max_gap) return std::nullopt;
  const double w = (t - a.t) / (b.t - a.t);
  return SE3(a.T_w_b.rotation().slerp(w, b.T_w_b.rotation()),
             (1 - w) * a.T_w_b.translation() + w * b.T_w_b.translation());
}

Association Associate(const std::vector<StampedPose>& est, const std::vector<StampedPose>& gt,
                      double max_gap) {
  Association a;
  for (const StampedPose& e : est) {
    const auto g = InterpolatePose(gt, e.t, max_gap);
    if (!g) continue;
    a.t.push_back(e.t);
    a.est.push_back(e.T_w_b);
    a.gt.push_back(*g);
  }
  return a;
}

Alignment AlignTrajectories(const std::vector<Vec3>& est, const std::vector<Vec3>& gt,
                            AlignMode mode) {
  Alignment al;
  const size_t n = est.size();
  if (mode == AlignMode::kNone || n == 0) return al;
  Vec3 me = Vec3::Zero(), mg = Vec3::Zero();
  for (size_t i = 0; i < n; ++i) {
    me += est[i];
    mg += gt[i];
  }
  me /= n;
  mg /= n;
  if (mode == AlignMode::kPosYaw) {
    // Minimise sum |g - (Rz(psi) e + t)|^2: psi from the xy cross-covariance (Horn in 2D).
    double a = 0, b = 0;
    for (size_t i = 0; i < n; ++i) {
      const Vec3 e = est[i] - me, g = gt[i] - mg;
      a += e.x() * g.x() + e.y() * g.y();
      b += e.x() * g.y() - e.y() * g.x();
    }
    const double psi = n >= 2 ? std::atan2(b, a) : 0.0;
    al.R = Eigen::AngleAxisd(psi, Vec3::UnitZ()).toRotationMatrix();
    al.t = mg - al.R * me;
    return al;
  }
  // Umeyama (1991): SVD of the cross-covariance, reflection guarded.
  Mat3 C = Mat3::Zero();
  double var_e = 0;
  for (size_t i = 0; i < n; ++i) {
    const Vec3 e = est[i] - me, g = gt[i] - mg;
    C += g * e.transpose();
    var_e += e.squaredNorm();
  }
  C /= n;
  var_e /= n;
  Eigen::JacobiSVD<Mat3> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 S = Mat3::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;
  al.R = svd.matrixU() * S * svd.matrixV().transpose();
  if (mode == AlignMode::kSim3 && var_e > 0)
    al.scale = (svd.singularValues().asDiagonal() * S).trace() / var_e;
  al.t = mg - al.scale * al.R * me;
  return al;
}

EvalResult EvaluateTrajectory(const std::vector<StampedPose>& est,
                              const std::vector<StampedPose>& gt, AlignMode mode,
                              const std::vector<double>& rpe_lengths, double max_gap) {
  const Association a = Associate(est, gt, max_gap);
  EvalResult r;
  r.mode = mode;
  r.poses = static_cast<int>(a.t.size());
  if (a.t.size() < 2)
    throw std::runtime_error("fewer than two estimate poses overlap the ground truth in time");
  std::vector<Vec3> pe, pg;
  for (size_t i = 0; i < a.t.size(); ++i) {
    pe.push_back(a.est[i].translation());
    pg.push_back(a.gt[i].translation());
  }
  r.alignment = AlignTrajectories(pe, pg, mode);
  double se = 0, sum = 0, sr = 0;
  std::vector<double> dist{0.0};
  for (size_t i = 0; i < a.t.size(); ++i) {
    const double e = (r.alignment.Apply(pe[i]) - pg[i]).norm();
    se += e * e;
    sum += e;
    r.ate_max_m = std::max(r.ate_max_m, e);
    const Mat3 R_err = a.gt[i].R().transpose() * r.alignment.R * a.est[i].R();
    const double ang = LogSO3(R_err).norm() * 180.0 / M_PI;
    sr += ang * ang;
    if (i > 0) dist.push_back(dist.back() + (pg[i] - pg[i - 1]).norm());
  }
  r.ate_rmse_m = std::sqrt(se / a.t.size());
  r.ate_mean_m = sum / a.t.size();
  r.rot_rmse_deg = std::sqrt(sr / a.t.size());
  r.path_length_m = dist.back();

  // RPE: for every start pose, the first pose at least `length` further along the ground
  // truth; error of the estimate's relative motion against the ground truth's.
  for (double length : rpe_lengths) {
    RpeSegment seg;
    seg.length_m = length;
    double st = 0, sp = 0, srot = 0;
    size_t j = 0;
    for (size_t i = 0; i < a.t.size(); ++i) {
      j = std::max(j, i);
      while (j < a.t.size() && dist[j] - dist[i] < length - 1e-9)
        ++j;  // tolerate rounding of the sums
      if (j >= a.t.size()) break;
      const SE3 d_gt = a.gt[i].Inverse() * a.gt[j];
      const SE3 d_raw = a.est[i].Inverse() * a.est[j];
      const SE3 d_est(d_raw.rotation(), r.alignment.scale * d_raw.translation());  // sim3: metric
      const SE3 err = d_gt.Inverse() * d_est;
      const double et = err.translation().norm();
      st += et * et;
      sp += 100.0 * et / (dist[j] - dist[i]);
      const double er = LogQuat(err.rotation()).norm() * 180.0 / M_PI;
      srot += er * er;
      ++seg.pairs;
    }
    if (seg.pairs > 0) {
      seg.trans_rmse_m = std::sqrt(st / seg.pairs);
      seg.trans_mean_pct = sp / seg.pairs;
      seg.rot_rmse_deg = std::sqrt(srot / seg.pairs);
    }
    r.rpe.push_back(seg);
  }
  return r;
}

std::string EvalSummaryLine(const EvalResult& r) {
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "ATE RMSE %.4f m (%s, %d poses, path %.1f m, %.3f %% of path), rotation %.3f deg",
                r.ate_rmse_m, AlignModeName(r.mode).c_str(), r.poses, r.path_length_m,
                r.path_length_m > 0 ? 100.0 * r.ate_rmse_m / r.path_length_m : 0.0, r.rot_rmse_deg);
  std::string s = buf;
  for (const RpeSegment& seg : r.rpe) {
    if (seg.pairs == 0) continue;
    std::snprintf(buf, sizeof(buf), "; RPE %.0f m: %.3f m (%.2f %%), %.2f deg", seg.length_m,
                  seg.trans_rmse_m, seg.trans_mean_pct, seg.rot_rmse_deg);
    s += buf;
  }
  return s;
}

std::string EvalJson(const EvalResult& r, const std::string& est_path, const std::string& gt_path) {
  char buf[1024];
  std::string s = "{\n";
  std::snprintf(buf, sizeof(buf),
                "  \"estimate\": \"%s\",\n  \"ground_truth\": \"%s\",\n  \"alignment\": \"%s\",\n  "
                "\"poses\": %d,\n"
                "  \"path_length_m\": %.4f,\n  \"ate_rmse_m\": %.6f,\n  \"ate_mean_m\": %.6f,\n  "
                "\"ate_max_m\": %.6f,\n"
                "  \"ate_pct_of_path\": %.5f,\n  \"rotation_rmse_deg\": %.5f,\n  \"scale\": "
                "%.6f,\n  \"rpe\": [",
                est_path.c_str(), gt_path.c_str(), AlignModeName(r.mode).c_str(), r.poses,
                r.path_length_m, r.ate_rmse_m, r.ate_mean_m, r.ate_max_m,
                r.path_length_m > 0 ? 100.0 * r.ate_rmse_m / r.path_length_m : 0.0, r.rot_rmse_deg,
                r.alignment.scale);
  s += buf;
  for (size_t i = 0; i < r.rpe.size(); ++i) {
    const RpeSegment& g = r.rpe[i];
    std::snprintf(buf, sizeof(buf),
                  "%s\n    {\"length_m\": %.1f, \"pairs\": %d, \"trans_rmse_m\": %.6f, "
                  "\"trans_mean_pct\": %.4f, "
                  "\"rot_rmse_deg\": %.5f}",
                  i ? "," : "", g.length_m, g.pairs, g.trans_rmse_m, g.trans_mean_pct,
                  g.rot_rmse_deg);
    s += buf;
  }
  s += "\n  ]\n}\n";
  return s;
}

}  // namespace mfvins
