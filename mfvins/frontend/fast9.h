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
// with AVX2 (64 with AVX-512BW): per polarity the best arc extreme of the ring values (the
// largest arc minimum, or smallest arc maximum), less the centre or from it, saturated. The
// 16 arcs are taken four at a time, which share six ring pixels, so the extreme costs 43
// vector min/max operations (79 when every arc was reduced on its own; 2026-12-17: the
// kernel went from 0.086 to 0.071 ms on the benchmark frames).
// Each row runs in two passes. The first tests every block of pixels on the compass
// pixels (ring 0, 4, 8, 12; every 9-arc holds two neighbouring ones), per polarity, and
// lists the blocks where some pixel passes, without branching on the outcome (on rendered
// garage frames about a quarter of the blocks of 32 pass). The second scores the listed blocks,
// one polarity at a time. The suppression visits only the blocks holding a score. Without
// AVX2 at run time it calls cv::FAST.
// The 64-lane kernel runs wherever the CPU has AVX-512BW. On the 2-core AMD EPYC host
// (2026-12-17) it took 0.059-0.065 ms against AVX2's 0.076-0.089 on the benchmark frames.
// On the Intel Xeon host an earlier 64-lane copy (before the grouped arcs) was 13 % slower
// than AVX2; pass Fast9Kernel::kAvx2 (the detector's `fast_kernel: avx2`) where that holds.
// Measured and not kept (interleaved): a second rejection on the even ring pixels (four in a
// row), which passes nearly every block the compass test passes (26 % of 27 %) and cost more
// than it saved; scoring both polarities without a branch; a mask to skip blocks (the lens
// and track masks leave few blocks of 32 entirely masked: slower); on the Intel Xeon host,
// one arc pass per lane (1 %, within the noise).
#include <opencv2/core.hpp>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

namespace mfvins {

// Corners of an 8-bit single-channel image (or a region of one: pixels outside it are never
// read), in raster order, with response = score and size 7 as cv::FAST gives them. Throws
// std::invalid_argument for other image types and thresholds outside [0, 255].
// `kernel` picks the code (benchmarks and tests compare them; all give the same corners):
// kAuto runs the widest vector code the CPU has, kOpenCv always cv::FAST. Asking for a
// kernel the CPU lacks throws std::invalid_argument; an image narrower than a vector block
// plus the ring gets the next narrower kernel, and cv::FAST below 38 columns.
enum class Fast9Kernel { kAuto, kAvx2, kOpenCv, kAvx512 };
void DetectFast9(const cv::Mat& gray, int threshold, std::vector<cv::KeyPoint>* keypoints,
                 Fast9Kernel kernel = Fast9Kernel::kAuto);
bool Fast9KernelAvailable(Fast9Kernel kernel);
// "auto", "avx2", "avx512", "opencv"; throws std::invalid_argument for other names.
Fast9Kernel ParseFast9Kernel(const std::string& name);
const char* Fast9KernelName(Fast9Kernel kernel);

// Whether DetectFast9 runs its own vector code on this CPU (false: it calls cv::FAST).
bool Fast9IsVectorized();

}  // namespace mfvins
