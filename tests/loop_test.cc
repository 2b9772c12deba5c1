// Loop closure's parts on cases whose answer is known: BRIEF on shifted and unrelated
// patches, the vocabulary on clustered descriptors (words, scores, the file round trip and
// broken files), and the 4-DoF pose graph undoing an injected drift from one true loop.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <random>

#include "mfvins/loop/brief.h"
#include "mfvins/loop/pose_graph.h"
#include "mfvins/loop/vocabulary.h"

namespace mfvins {
namespace {

cv::Mat NoiseImage(unsigned seed, int w = 200, int h = 120) {
  cv::Mat img(h, w, CV_8U);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
  return img;
}

TEST(Brief, SamePlaceSameBitsOtherPlaceHalfTheBits) {
  const BriefExtractor brief;
  const cv::Mat a = NoiseImage(1);
  cv::Mat shifted;  // the same texture moved 7 px right
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 7, 0, 1, 0);
  cv::warpAffine(a, shifted, M, a.size(), cv::INTER_NEAREST, cv::BORDER_REFLECT);
  std::vector<bool> va, vb, vc;
  std::vector<Vec2> px, px_shifted;  // a grid of patch centres
  for (int y = 20; y <= 100; y += 10)
    for (int x = 20; x <= 170; x += 10) px.emplace_back(x, y), px_shifted.emplace_back(x + 7, y);
  const auto da = brief.Describe(brief.Prepare(a), px, &va);
  const auto db = brief.Describe(brief.Prepare(shifted), px_shifted, &vb);
  const auto dc = brief.Describe(brief.Prepare(NoiseImage(2)), px, &vc);
  double same = 0, other = 0;
  for (size_t i = 0; i < px.size(); ++i) {
    ASSERT_TRUE(va[i] && vb[i] && vc[i]);
    EXPECT_LE(Hamming(da[i], db[i]), 10) << i;  // only the smoothing at the border differs
    same += Hamming(da[i], db[i]) / static_cast<double>(px.size());
    other += Hamming(da[i], dc[i]) / static_cast<double>(px.size());
  }
  EXPECT_LT(same, 2.0);
  EXPECT_GT(other, 70.0);  // unrelated: far from the same patch (smoothing correlates bits)
  // Patches leaving the image are refused, not read out of bounds.
  std::vector<bool> v;
  brief.Describe(brief.Prepare(a), {{3, 3}, {199, 60}, {100, std::nan("")}}, &v);
  EXPECT_FALSE(v[0] || v[1] || v[2]);
}

// Images made of descriptors near a few hundred random centres: each image draws from its
// own subset of centres.
struct Clustered {
  std::vector<Descriptor> centres;
  std::vector<std::vector<Descriptor>> images;
  std::vector<std::vector<int>> image_centres;
};

Descriptor Flip(Descriptor d, int bits, std::mt19937& rng) {
  for (int k = 0; k < bits; ++k) {
    const int b = rng() % 256;
    d[b >> 6] ^= uint64_t{1} << (b & 63);
  }
  return d;
}

Clustered MakeClustered(int centres, int images, int per_image, unsigned seed) {
  std::mt19937_64 rng64(seed);
  std::mt19937 rng(seed);
  Clustered c;
  for (int i = 0; i < centres; ++i) c.centres.push_back({rng64(), rng64(), rng64(), rng64()});
  for (int i = 0; i < images; ++i) {
    std::vector<Descriptor> img;
    std::vector<int> used;
    for (int k = 0; k < per_image; ++k) {
      const int ci = (i * 7 + k % 20) % centres;  // 20 centres per image
      used.push_back(ci);
      img.push_back(Flip(c.centres[ci], 8, rng));
    }
    c.images.push_back(img);
    c.image_centres.push_back(used);
  }
  return c;
}

TEST(Vocabulary, WordsFollowClustersAndScoresRankImages) {
  const Clustered c = MakeClustered(200, 60, 100, 5);
  VocabularyOptions o;
  o.branching = 10;
  o.depth = 3;
  const Vocabulary v = Vocabulary::Train(c.images, o);
  EXPECT_GT(v.words(), 100u);
  EXPECT_LE(v.words(), 1000u);
  // Fresh noisy copies of a centre land on the centre's word (mostly: 8 of 256 bits flipped).
  std::mt19937 rng(99);
  int same = 0, trials = 0;
  for (int ci = 0; ci < 200; ci += 10) {
    const uint32_t w = v.WordOf(c.centres[ci]);
    for (int k = 0; k < 10; ++k, ++trials) same += v.WordOf(Flip(c.centres[ci], 8, rng)) == w;
  }
  EXPECT_GT(same, 0.9 * trials);
  // An image scores 1 with itself, high with a fresh image of its centres, low with others.
  const BowVector a = v.Transform(c.images[3]);
  std::vector<Descriptor> again;
  for (int ci : c.image_centres[3]) again.push_back(Flip(c.centres[ci], 8, rng));
  const BowVector b = v.Transform(again);
  const BowVector other = v.Transform(c.images[20]);  // centres 140-159, none shared
  double l1 = 0;
  for (const auto& [w, x] : a) l1 += x;
  EXPECT_NEAR(l1, 1.0, 1e-5);
  EXPECT_NEAR(BowScore(a, a), 1.0, 1e-5);
  EXPECT_GT(BowScore(a, b), 0.7);
  EXPECT_LT(BowScore(a, other), 0.1);
}

TEST(Vocabulary, FileRoundTripAndBrokenFilesAreOneLineErrors) {
  const Clustered c = MakeClustered(100, 30, 60, 6);
  VocabularyOptions o;
  o.depth = 2;
  const Vocabulary v = Vocabulary::Train(c.images, o);
  const std::string dir = testing::TempDir() + "/mfvins_vocab_test";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/v.mfvoc";
  v.Save(path);
  const Vocabulary w = Vocabulary::Load(path);
  EXPECT_EQ(w.words(), v.words());
  EXPECT_EQ(w.nodes(), v.nodes());
  for (const auto& img : c.images) {
    const BowVector a = v.Transform(img), b = w.Transform(img);
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].first, b[i].first);
      EXPECT_FLOAT_EQ(a[i].second, b[i].second);
    }
  }
  auto error_of = [](const std::string& p) {
    try {
      Vocabulary::Load(p);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of(dir + "/missing.mfvoc").find("missing.mfvoc: cannot open"), std::string::npos);
  {
    std::ofstream f(dir + "/bad.mfvoc", std::ios::binary);
    f << "not a vocabulary at all";
  }
  EXPECT_NE(error_of(dir + "/bad.mfvoc").find("bad magic"), std::string::npos);
  std::filesystem::copy_file(path, dir + "/short.mfvoc",
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(dir + "/short.mfvoc", std::filesystem::file_size(path) / 2);
  EXPECT_NE(error_of(dir + "/short.mfvoc").find("truncated"), std::string::npos);
  for (const std::string& m : {error_of(dir + "/bad.mfvoc"), error_of(dir + "/short.mfvoc")})
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

// A drive around a 20 x 12 m rectangle back to its start; the odometry drifts in yaw
// (0.1 deg per node) and scale (2 %); one true loop edge between the last and the first node.
TEST(PoseGraph, OneTrueLoopUndoesInjectedDrift) {
  std::vector<SE3> truth;
  const int n = 64;
  for (int i = 0; i < n; ++i) {
    const double s = 64.0 * i / n;  // perimeter position [m]
    Vec3 p;
    double yaw;
    if (s < 20)
      p = Vec3(s, 0, 0), yaw = 0;
    else if (s < 32)
      p = Vec3(20, s - 20, 0), yaw = M_PI / 2;
    else if (s < 52)
      p = Vec3(20 - (s - 32), 12, 0), yaw = M_PI;
    else
      p = Vec3(0, 12 - (s - 52), 0), yaw = -M_PI / 2;
    const Mat3 R = RotZ(yaw) * Eigen::AngleAxisd(0.02, Vec3::UnitX()).toRotationMatrix();
    truth.emplace_back(R, p + Vec3(0, 0, 0.45));
  }
  std::vector<SE3> odo = {truth[0]};
  for (int i = 1; i < n; ++i) {
    const SE3 rel = truth[i - 1].Inverse() * truth[i];
    const SE3 drift(Mat3(RotZ(0.1 * M_PI / 180.0)), Vec3::Zero());
    odo.push_back(odo.back() * SE3(rel.rotation(), 1.02 * rel.translation()) * drift);
  }
  PoseGraph g;
  for (int i = 0; i < n; ++i) g.AddNode(i, odo[i], 0, odo[i]);
  const double before = (odo[n - 1].translation() - truth[n - 1].translation()).norm();
  g.AddLoop(0, n - 1, truth[0].Inverse() * truth[n - 1]);
  g.Optimize();
  const double after = (g.Pose(n - 1).translation() - truth[n - 1].translation()).norm();
  EXPECT_GT(before, 1.0);
  EXPECT_LT(after, 0.15 * before);  // 4 DoF cannot undo all of a scale drift
  double worst = 0;
  for (int i = 0; i < n; ++i)
    worst = std::max(worst, (g.Pose(i).translation() - truth[i].translation()).norm());
  EXPECT_LT(worst, 0.5 * before);
  // Roll and pitch stay the odometry's; the correction maps the odometry pose onto Pose().
  for (int i = 0; i < n; i += 9) {
    const Mat3 tilt_odo = RotZ(YawOf(odo[i].R())).transpose() * odo[i].R();
    const Mat3 tilt_pg = RotZ(YawOf(g.Pose(i).R())).transpose() * g.Pose(i).R();
    EXPECT_LT((tilt_odo - tilt_pg).norm(), 1e-9);
    const SE3 c = g.Correction(i) * odo[i];
    EXPECT_LT((c.translation() - g.Pose(i).translation()).norm(), 1e-9);
    EXPECT_LT((c.R() - g.Pose(i).R()).norm(), 1e-9);
  }
}

TEST(PoseGraph, WithoutLoopsTheOdometryStandsAndSegmentsHoldTheirStart) {
  PoseGraph g;
  const SE3 a(Mat3(RotZ(0.3)), Vec3(1, 2, 0)), b(Mat3(RotZ(0.5)), Vec3(2, 2.5, 0));
  g.AddNode(0, a, 0, a);
  g.AddNode(1, b, 0, b);
  const SE3 c(Mat3(RotZ(-1.0)), Vec3(50, 0, 0));  // after a reset: another frame
  g.AddNode(2, c, 1, c);
  g.Optimize();
  EXPECT_LT((g.Pose(1).translation() - b.translation()).norm(), 1e-9);
  EXPECT_LT((g.Pose(2).translation() - c.translation()).norm(), 1e-9);
}

}  // namespace
}  // namespace mfvins
