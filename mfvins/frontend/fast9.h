#pragma once
// FAST-9 corners (Rosten and Drummond, "Machine learning for high-speed corner detection",
// ECCV 2006) on the 16-pixel Bresenham ring of radius 3, with non-maximum suppression.
//
// A pixel p is a corner when 9 contiguous ring pixels are all brighter than I_p + t or all
// darker than I_p - t. Its score is the largest threshold at which it would still be one:
//   s(p) = max over the 16 arcs A of 9 contiguous ring pixels of
//          max( min_{q in A} (I_p - I_q), min_{q in A} (I_q - I_p) ) - 1,
// and a corner is kept when its score is strictly above the scores of its 8 neighbours
// (0 where a neighbour is no corner). These are OpenCV's definitions, so the output equals
// cv::FAST(gray, kps, t, true) point for point, order and responses included: the frontend
// test holds them to that on rendered, real and random images.
//
// The segment test and the score come out of one computation, done for 32 pixels at once
// with AVX2 (saturating differences, arc minima by doubling: pairs, quads, eights, nine),
// after two cheap rejections: every 9-arc holds two neighbouring compass pixels (ring 0, 4,
// 8, 12) and four consecutive even ones. The suppression compares 32 scores with their
// neighbours at once. Without AVX2 at run time it calls cv::FAST. Tried on 2026-12-16 and not kept,
// as neither was faster on the project's Intel Xeon host (interleaved in `frontend_bench`):
// a 64-lane AVX-512BW copy of the kernel (the same corners, 13 % slower), and one arc pass
// per lane instead of two (no pixel has both a bright and a dark 9-arc; 1 % faster, within
// the noise). Profiling puts half the kernel's time in the compass rejection.
#include <opencv2/core.hpp>
#include <opencv2/core/types.hpp>
#include <vector>

namespace mfvins {

// Corners of an 8-bit single-channel image (or a region of one: pixels outside it are never
// read), in raster order, with response = score and size 7 as cv::FAST gives them. Throws
// std::invalid_argument for other image types and thresholds outside [0, 255].
// `kernel` picks the code (benchmarks and tests compare them): kAuto runs the vector code
// where the CPU has it, kOpenCv always cv::FAST. Asking for AVX2 on a CPU without it throws
// std::invalid_argument; an image narrower than a vector block plus the ring gets cv::FAST.
enum class Fast9Kernel { kAuto, kAvx2, kOpenCv };
void DetectFast9(const cv::Mat& gray, int threshold, std::vector<cv::KeyPoint>* keypoints,
                 Fast9Kernel kernel = Fast9Kernel::kAuto);
bool Fast9KernelAvailable(Fast9Kernel kernel);
const char* Fast9KernelName(Fast9Kernel kernel);

// Whether DetectFast9 runs its own vector code on this CPU (false: it calls cv::FAST).
bool Fast9IsVectorized();

}  // namespace mfvins
