#include "mfvins/frontend/cross_camera.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

namespace mfvins {

std::vector<CameraPair> FindCameraPairs(const CameraRig& rig, double lens_fov_deg,
                                        double margin_deg) {
  std::vector<CameraPair> pairs;
  const int n = static_cast<int>(rig.cameras.size());
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      if (a == b) continue;
      // T_cb_ca = T_cb_b T_b_ca.
      const SE3 T_b_a = rig.cameras[b].T_c_b * rig.cameras[a].T_b_c();
      CameraPair p;
      p.a = a;
      p.b = b;
      p.R_b_a = T_b_a.rotation().toRotationMatrix();
      p.t_b_a = T_b_a.translation();
      const Vec3 axis_a_in_b = p.R_b_a * Vec3::UnitZ();
      p.axis_angle_deg = IncidenceAngle(axis_a_in_b) * 180.0 / M_PI;
      // Two cones of half-angle fov/2 - margin share directions when their axes are closer
      // than the sum of the half-angles.
      if (p.axis_angle_deg < lens_fov_deg - 2.0 * margin_deg) pairs.push_back(p);
    }
  return pairs;
}

std::string DescribeCameraPairs(const std::vector<CameraPair>& pairs) {
  std::string s;
  std::set<std::pair<int, int>> seen;
  for (const CameraPair& p : pairs) {
    const std::pair<int, int> key(std::min(p.a, p.b), std::max(p.a, p.b));
    if (!seen.insert(key).second) continue;
    if (!s.empty()) s += ' ';
    s += std::to_string(key.first) + "-" + std::to_string(key.second);
  }
  return s.empty() ? "none" : s;
}

double EpipolarAngle(const CameraPair& pair, const Vec3& f_a, const Vec3& f_b) {
  const Vec3 n = (pair.R_b_a * f_a).cross(pair.t_b_a);
  if (!(n.norm() > 1e-12)) return 0.0;
  return std::asin(std::min(1.0, std::abs(n.normalized().dot(f_b.normalized()))));
}

std::optional<double> TriangulatePairRange(const CameraPair& pair, const Vec3& f_a,
                                           const Vec3& f_b) {
  // Ray a in b's frame: t + s_a d_a; ray b: s_b d_b. Closest approach of the two lines.
  const Vec3 d_a = (pair.R_b_a * f_a).normalized(), d_b = f_b.normalized();
  const Vec3& w = pair.t_b_a;
  const double b = d_a.dot(d_b), d = d_a.dot(w), e = d_b.dot(w);
  const double denom = 1.0 - b * b;
  if (!(denom > 1e-10)) return std::nullopt;
  const double s_a = (b * e - d) / denom, s_b = (e - b * d) / denom;
  if (!(s_a > 0.0) || !(s_b > 0.0)) return std::nullopt;
  return s_a;
}

namespace {

// b's pixel of a's ray f_a at inverse depth rho.
std::optional<Vec2> ProjectAt(const CameraPair& pair, const CameraModel& cam_b, const Vec3& f_a,
                              double rho) {
  return cam_b.Project(pair.R_b_a * f_a + rho * pair.t_b_a);
}

}  // namespace

std::optional<Mat2> LocalAffine(const CameraPair& pair, const CameraModel& cam_a,
                                const CameraModel& cam_b, const Vec2& px_a, double rho) {
  const double h = 1.0;  // [px]
  const auto f0 = cam_a.Unproject(px_a);
  const auto fx = cam_a.Unproject(px_a + Vec2(h, 0));
  const auto fy = cam_a.Unproject(px_a + Vec2(0, h));
  if (!f0 || !fx || !fy) return std::nullopt;
  const auto q0 = ProjectAt(pair, cam_b, *f0, rho);
  const auto qx = ProjectAt(pair, cam_b, *fx, rho);
  const auto qy = ProjectAt(pair, cam_b, *fy, rho);
  if (!q0 || !qx || !qy) return std::nullopt;
  Mat2 A;
  A.col(0) = (*qx - *q0) / h;
  A.col(1) = (*qy - *q0) / h;
  if (!A.allFinite() || std::abs(A.determinant()) < 1e-3) return std::nullopt;
  return A;
}

CrossMatch MatchAcross(const CameraPair& pair, const CameraModel& cam_a, const CameraModel& cam_b,
                       const cv::Mat& image_a, const cv::Mat& image_b, const Vec2& px_a,
                       const Vec2& v_a, double shift_a, double shift_b, const CrossCameraOptions& o,
                       const cv::Mat& half_a, const cv::Mat& half_b, double prior_range) {
  CrossMatch m;
  auto fail = [&](const char* why) {
    m.why = why;
    return m;
  };
  const double max_inc = o.max_incidence_deg * M_PI / 180.0;
  const auto f_a_opt = cam_a.Unproject(px_a - v_a * shift_a);  // at the bundle's time
  if (!f_a_opt || IncidenceAngle(*f_a_opt) > max_inc) return fail("outside");
  const Vec3 f_a = *f_a_opt;
  if (IncidenceAngle(pair.R_b_a * f_a) > max_inc) return fail("outside");
  const auto A0_opt = LocalAffine(pair, cam_a, cam_b, px_a, 0.0);
  if (!A0_opt) return fail("outside");
  const Mat2 A0 = *A0_opt;
  const Vec2 v_b = A0 * v_a;
  const Vec2 to_image_b = v_b * shift_b;  // bundle time -> b's image time
  // Candidates along the epipolar curve, about a pixel apart, searched at half resolution
  // (a quarter of the samples; the full-resolution fit then starts within a pixel or two).
  const bool coarse_search = !half_a.empty() && !half_b.empty();
  const double level = coarse_search ? 0.5 : 1.0;
  // The full patch (with its gradients for the fit) is cut only once the search has a peak.
  std::shared_ptr<const ReferencePatch> patch, search_patch;
  if (coarse_search) {
    search_patch =
        CutReferencePatch(half_a, px_a * level, std::max(2, o.patch_half / 2), /*for_fit=*/false);
  } else {
    search_patch = patch = CutReferencePatch(image_a, px_a, o.patch_half);
  }
  if (!search_patch) return fail("texture");
  const cv::Mat& search_b = coarse_search ? half_b : image_b;
  const double rho_max = 1.0 / std::max(o.min_depth_m, 1e-3);
  double rho_lo = 0.0, rho_hi = rho_max;
  if (prior_range > 0.0 && o.prior_window > 1.0) {
    rho_lo = std::min(rho_max, 1.0 / (prior_range * o.prior_window));
    rho_hi = std::min(rho_max, o.prior_window / prior_range);
  }
  double length = 0.0;
  std::optional<Vec2> prev = ProjectAt(pair, cam_b, f_a, rho_lo);
  if (!prev) return fail("outside");
  const int coarse = 16;
  for (int i = 1; i <= coarse; ++i) {
    const auto q = ProjectAt(pair, cam_b, f_a, rho_lo + (rho_hi - rho_lo) * i / coarse);
    if (!q) break;
    length += (*q - *prev).norm();
    prev = q;
  }
  const int n = std::max(2, static_cast<int>(std::ceil(length * level)) + 1);
  std::vector<double> score(n, -1.0);
  std::vector<Vec2> cand(n, Vec2::Zero());
  for (int i = 0; i < n; ++i) {
    const double rho = rho_lo + (rho_hi - rho_lo) * i / (n - 1);
    const auto q = ProjectAt(pair, cam_b, f_a, rho);
    if (!q) break;
    cand[i] = *q + to_image_b;
    if (!cam_b.IsInImage(cand[i], o.patch_half + 2.0)) continue;
    score[i] = WarpedZncc(*search_patch, search_b, cand[i] * level, A0);
  }
  const int best = static_cast<int>(std::max_element(score.begin(), score.end()) - score.begin());
  if (score[best] < o.min_zncc - 0.15) return fail("no peak");
  double second = -1.0;
  for (int i = 0; i < n; ++i)
    if ((cand[i] - cand[best]).norm() > 3.0 / level) second = std::max(second, score[i]);
  if (score[best] - second < o.min_peak_ratio) return fail("ambiguous");

  // Affine refinement, then the checks.
  if (!patch) patch = CutReferencePatch(image_a, px_a, o.patch_half);
  if (!patch) return fail("texture");
  const AffineFit fit = FitAffine(*patch, image_b, cand[best], A0, 15);
  if (!fit.converged) return fail("fit");
  if (fit.zncc < o.min_zncc) return fail("zncc");
  const auto f_b_opt = cam_b.Unproject(fit.px - to_image_b);
  if (!f_b_opt) return fail("outside");
  const Vec3 f_b = *f_b_opt;
  Mat23 J;
  if (!cam_b.Project(f_b, &J)) return fail("outside");
  const Vec3 n_plane = (pair.R_b_a * f_a).cross(pair.t_b_a).normalized();
  const Vec3 n_perp = (n_plane - n_plane.dot(f_b) * f_b).normalized();  // tangent at f_b
  m.epipolar_px = EpipolarAngle(pair, f_a, f_b) * (J * n_perp).norm();
  if (!(m.epipolar_px <= o.max_epipolar_px)) return fail("epipolar");
  const auto range = TriangulatePairRange(pair, f_a, f_b);
  if (!range || *range < 0.9 * o.min_depth_m) return fail("behind");
  // Backward: b's patch at the match must lead back to the feature in a.
  const auto patch_b = CutReferencePatch(image_b, fit.px, o.patch_half);
  if (!patch_b) return fail("texture");
  const AffineFit back = FitAffine(*patch_b, image_a, px_a, fit.A.inverse(), 15);
  if (!back.converged || back.zncc < o.min_zncc || (back.px - px_a).norm() > o.backward_px)
    return fail("backward");
  m.ok = true;
  m.px_b = fit.px;
  m.velocity_b = fit.A * v_a;
  m.bearing_b = f_b;
  m.range_a = *range;
  m.zncc = fit.zncc;
  return m;
}

}  // namespace mfvins
