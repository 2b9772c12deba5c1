// The frontend's FAST-9 against OpenCV's: the same corners, in the same order, with the same
// responses, on real fisheye and pinhole images, on noise at several thresholds, on
// saturated blocks and on regions of images (which must never read outside the region).
#include "mfvins/frontend/fast9.h"

#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "support/test_paths.h"

namespace mfvins {
namespace {

// The kernels this CPU runs (the automatic choice and each vector kernel it has).
std::vector<Fast9Kernel> Kernels() {
  std::vector<Fast9Kernel> k;
  for (Fast9Kernel c : {Fast9Kernel::kAuto, Fast9Kernel::kAvx2, Fast9Kernel::kAvx512})
    if (Fast9KernelAvailable(c)) k.push_back(c);
  return k;
}

// Number of corners compared, for every kernel this CPU runs; fails with the first difference.
size_t ExpectSameAsOpenCv(const cv::Mat& img, int threshold) {
  std::vector<cv::KeyPoint> theirs;
  cv::FAST(img, theirs, threshold, true);
  for (Fast9Kernel k : Kernels()) {
    std::vector<cv::KeyPoint> ours;
    DetectFast9(img, threshold, &ours, k);
    EXPECT_EQ(ours.size(), theirs.size())
        << Fast9KernelName(k) << " " << img.cols << "x" << img.rows << " t=" << threshold;
    for (size_t i = 0; i < std::min(ours.size(), theirs.size()); ++i) {
      const bool same = ours[i].pt == theirs[i].pt && ours[i].response == theirs[i].response &&
                        ours[i].size == theirs[i].size;
      EXPECT_TRUE(same) << Fast9KernelName(k) << " corner " << i << ": ours (" << ours[i].pt.x
                        << ", " << ours[i].pt.y << ") " << ours[i].response << ", OpenCV ("
                        << theirs[i].pt.x << ", " << theirs[i].pt.y << ") " << theirs[i].response;
      if (!same) break;
    }
  }
  return theirs.size();
}

cv::Mat To8Bit(const cv::Mat& img) {
  if (img.depth() == CV_8U) return img;
  cv::Mat out;
  img.convertTo(out, CV_8U, 255.0 / 65535.0);
  return out;
}

// The comparisons below hold on either path; this holds the dispatch: the vector code runs
// wherever the CPU has AVX2 (a broken check would silently fall back to cv::FAST).
TEST(Fast9, UsesItsVectorCodeWhereTheCpuHasAvx2) {
#if defined(__x86_64__) || defined(__i386__)
  const bool avx2 = __builtin_cpu_supports("avx2") != 0;
  const bool avx512 =
      __builtin_cpu_supports("avx512f") != 0 && __builtin_cpu_supports("avx512bw") != 0;
#else
  const bool avx2 = false, avx512 = false;
#endif
  EXPECT_EQ(Fast9IsVectorized(), avx2);
  EXPECT_EQ(Fast9KernelAvailable(Fast9Kernel::kAvx2), avx2);
  EXPECT_EQ(Fast9KernelAvailable(Fast9Kernel::kAvx512), avx512);
  std::printf("vectorized: %s\n",
              avx512 ? "yes (AVX-512BW)" : (Fast9IsVectorized() ? "yes (AVX2)" : "no (cv::FAST)"));
  // Asking for a kernel the CPU lacks is refused in one line, not run.
  std::vector<cv::KeyPoint> kps;
  if (!avx2) {
    EXPECT_THROW(DetectFast9(cv::Mat(100, 100, CV_8U, cv::Scalar(0)), 20, &kps, Fast9Kernel::kAvx2),
                 std::invalid_argument);
  }
  if (!avx512) {
    EXPECT_THROW(
        DetectFast9(cv::Mat(100, 100, CV_8U, cv::Scalar(0)), 20, &kps, Fast9Kernel::kAvx512),
        std::invalid_argument);
  }
}

TEST(Fast9, MatchesOpenCvOnRealImages) {
  const std::string d = test::SharedDataDir();
  size_t corners = 0;
  for (const std::string f :
       {"/tumvi_fisheye/seq_1024_frame0.png", "/tumvi_fisheye/seq_1024_frame1.png",
        "/tumvi_fisheye/room_512_cam0.png",
        "/euroc_V1_01_micro/mav0/cam0/data/1403715273262142976.png"}) {
    const cv::Mat raw = cv::imread(d + f, cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(raw.empty()) << f;
    cv::Mat gray = To8Bit(raw);
    if (gray.channels() > 1) cv::cvtColor(gray, gray, cv::COLOR_BGR2GRAY);
    for (int t : {5, 10, 20, 40}) corners += ExpectSameAsOpenCv(gray, t);
  }
  EXPECT_GT(corners, 1000u);  // the comparison saw real corners
}

TEST(Fast9, MatchesOpenCvOnNoiseAndSaturatedBlocks) {
  std::mt19937 rng(7);
  size_t corners = 0;
  // The narrowest image each kernel takes (38 and 70 columns), one less, blocks that overlap
  // the one before them (101, 133), and fewer rows than the ring needs (6).
  for (const cv::Size size :
       {cv::Size(640, 360), cv::Size(38, 7), cv::Size(101, 53), cv::Size(37, 40), cv::Size(200, 6),
        cv::Size(70, 7), cv::Size(69, 20), cv::Size(133, 11)}) {
    cv::Mat noise(size, CV_8U);
    cv::randu(noise, 0, 256);
    for (int t : {0, 1, 20, 60, 254, 255}) corners += ExpectSameAsOpenCv(noise, t);
    // Blocks of 0 and 255 with single bright and dark pixels: the saturating differences'
    // extremes and exact ties in the non-maximum suppression.
    cv::Mat blocks(size, CV_8U, cv::Scalar(0));
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        if (((x / 5) + (y / 4)) % 2) blocks.at<uchar>(y, x) = 255;
        if (rng() % 17 == 0) blocks.at<uchar>(y, x) = static_cast<uchar>(rng() % 2 ? 255 : 0);
        if (rng() % 29 == 0) blocks.at<uchar>(y, x) = 128;
      }
    for (int t : {1, 20, 127, 200}) corners += ExpectSameAsOpenCv(blocks, t);
  }
  EXPECT_GT(corners, 10000u);
}

TEST(Fast9, RegionsOfAnImageSeeOnlyTheRegion) {
  // A region's border is the image border: corners 3 pixels inside it, no reads outside.
  cv::Mat img(240, 320, CV_8U);
  cv::randu(img, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.8);
  for (const cv::Rect r : {cv::Rect(0, 0, 86, 66), cv::Rect(77, 57, 86, 66),
                           cv::Rect(234, 174, 86, 66), cv::Rect(5, 9, 300, 40)}) {
    const cv::Mat roi = img(r);
    ASSERT_FALSE(roi.isContinuous() && r.width != img.cols);
    ExpectSameAsOpenCv(roi, 10);
  }
}

TEST(Fast9, RejectsImagesItCannotRead) {
  std::vector<cv::KeyPoint> kps;
  EXPECT_THROW(DetectFast9(cv::Mat(10, 10, CV_16U), 20, &kps), std::invalid_argument);
  EXPECT_THROW(DetectFast9(cv::Mat(10, 10, CV_8UC3), 20, &kps), std::invalid_argument);
  EXPECT_THROW(DetectFast9(cv::Mat(40, 40, CV_8U), 256, &kps), std::invalid_argument);
  EXPECT_THROW(DetectFast9(cv::Mat(40, 40, CV_8U), -1, &kps), std::invalid_argument);
}

}  // namespace
}  // namespace mfvins
