// Motion blur (`sensor: {exposure_ms: E}`): an image integrated over its exposure loses
// gradient energy along the image motion and keeps it across; at rest it is the instant image.
// Both backends, on the rotational square's fastest turn in place (1.5 rad/s).
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "renderer/render_rig.h"
#include "sim/scenario.h"
#include "sim/simulation.h"
#include "support/test_paths.h"

namespace mfvins {
namespace {

sim::Scenario Square(double exposure_ms, int samples = 0) {
  sim::Scenario sc =
      sim::LoadScenario(test::SourceDir() + "/scenarios/rotational_square.yaml", test::SourceDir());
  sc.sensor.exposure_ms = exposure_ms;
  sc.sensor.exposure_samples = samples;
  sc.sensor.noise_std_dn = 0.0f;  // read noise would add gradient energy in every direction
  return sc;
}

// Where the body turns fastest, and where it is most at rest (turn and travel).
struct Moments {
  double t_turn = 0.0, rate = 0.0, t_rest = 0.0;
};
Moments FindMoments(const sim::Trajectory& trajectory) {
  Moments m;
  double least = 1e9;
  for (double t = 1.0; t < trajectory.duration() - 1.0; t += 0.01) {
    const auto s = trajectory.StateAt(t);
    const double w = s.omega_b.norm(), motion = w + s.v_w.norm();
    if (w > m.rate) {
      m.rate = w;
      m.t_turn = t;
    }
    if (motion < least) {
      least = motion;
      m.t_rest = t;
    }
  }
  return m;
}

// Gradient energy along the unit image direction d and across it, over the pixels that see a
// surface in the central part of the image.
struct Energy {
  double along = 0.0, across = 0.0;
};
Energy GradientEnergy(const render::CameraFrame& f, const Vec2& d) {
  cv::Mat g, gx, gy;
  f.gray.convertTo(g, CV_32F);
  cv::Sobel(g, gx, CV_32F, 1, 0, 3);
  cv::Sobel(g, gy, CV_32F, 0, 1, 3);
  Energy e;
  const int w = g.cols, h = g.rows;
  for (int v = h / 2 - 60; v < h / 2 + 60; ++v) {
    for (int u = w / 2 - 100; u < w / 2 + 100; ++u) {
      if (!f.valid.at<uchar>(v, u)) continue;
      const double a = d.x() * gx.at<float>(v, u) + d.y() * gy.at<float>(v, u);
      const double c = -d.y() * gx.at<float>(v, u) + d.x() * gy.at<float>(v, u);
      e.along += a * a;
      e.across += c * c;
    }
  }
  return e;
}

// The image motion at camera 0's centre over the exposure, as a unit direction.
Vec2 FlowAtCentre(const sim::Simulation& sim, double t, double exposure_s) {
  const auto rig = render::MakeRenderRig(sim.rig());
  const auto& lens = rig[0].lens;
  const double shift = sim.rig().cameras[0].timeshift_cam_imu;
  const SE3 a = sim.trajectory().Pose(t + shift - 0.5 * exposure_s) * rig[0].T_b_c;
  const SE3 b = sim.trajectory().Pose(t + shift + 0.5 * exposure_s) * rig[0].T_b_c;
  const Vec2 centre(0.5 * lens.width(), 0.5 * lens.height());
  const Vec3 p_a = 5.0 * lens.Unproject(centre).value();  // a point 5 m out along the ray
  const Vec3 p_b = b.Inverse() * (a * p_a);
  return (lens.Project(p_b).value() - centre).normalized();
}

class MotionBlur : public ::testing::TestWithParam<render::Backend> {};

TEST_P(MotionBlur, SmearsAlongTheImageMotionOfAFastTurn) {
  sim::SimulationOptions so;
  so.backend = GetParam();
  so.imu = false;
  sim::Simulation blurred(Square(10.0), so), instant(Square(0.0), so);
  const Moments m = FindMoments(blurred.trajectory());
  ASSERT_GT(m.rate, 1.4);
  const double t = std::round(m.t_turn * 20.0) / 20.0;
  // 1.5 rad/s over 10 ms at about 200 px/rad: some 3 px of smear, so several instants.
  EXPECT_GE(blurred.ExposureSamples(t), 5);
  EXPECT_EQ(instant.ExposureSamples(t), 1);
  const Vec2 d = FlowAtCentre(blurred, t, 0.010);
  const Energy b = GradientEnergy(blurred.RenderFrame(t)[0], d);
  const Energy i = GradientEnergy(instant.RenderFrame(t)[0], d);
  const double along = b.along / i.along, across = b.across / i.across;
  std::printf(
      "turn at %.2f s (%.2f rad/s), flow (%.2f, %.2f): gradient energy kept %.3f along, "
      "%.3f across\n",
      t, m.rate, d.x(), d.y(), along, across);
  EXPECT_LT(along, 0.75);
  EXPECT_GT(across, along + 0.15);
}

TEST_P(MotionBlur, NoneAtRest) {
  sim::SimulationOptions so;
  so.backend = GetParam();
  so.imu = false;
  // Forced to integrate over 7 instants even though nothing moves.
  sim::Simulation forced(Square(10.0, 7), so), automatic(Square(10.0), so),
      instant(Square(0.0), so);
  const Moments m = FindMoments(forced.trajectory());
  const double t = std::round(m.t_rest * 20.0) / 20.0;
  EXPECT_EQ(automatic.ExposureSamples(t), 1);
  const auto f = forced.RenderFrame(t), g = instant.RenderFrame(t);
  for (size_t c = 0; c < f.size(); ++c) {
    const Vec2 d(1.0, 0.0);
    const Energy a = GradientEnergy(f[c], d), b = GradientEnergy(g[c], d);
    EXPECT_NEAR(a.along / b.along, 1.0, 0.03) << "camera " << c << " at " << t << " s";
    EXPECT_NEAR(a.across / b.across, 1.0, 0.03) << "camera " << c << " at " << t << " s";
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, MotionBlur,
                         ::testing::Values(render::Backend::kEmbree, render::Backend::kOsmesa),
                         [](const auto& info) {
                           return info.param == render::Backend::kEmbree ? std::string("Embree")
                                                                         : std::string("Osmesa");
                         });

TEST(MotionBlurConfig, BadExposuresAreRefusedInOneLine) {
  // 60 ms is longer than a frame at 20 Hz.
  sim::SimulationOptions so;
  so.render = false;
  so.imu = false;
  try {
    sim::Simulation sim(Square(60.0), so);
    ADD_FAILURE() << "a 60 ms exposure at 20 Hz was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("sensor/exposure_ms"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace mfvins
