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
// neighbours at once. Without AVX2 at run time it calls cv::FAST.
#include <opencv2/core.hpp>
#include <opencv2/core/types.hpp>
#include <vector>

namespace mfvins {

// Corners of an 8-bit single-channel image (or a region of one: pixels outside it are never
// read), in raster order, with response = score and size 7 as cv::FAST gives them. Throws
// std::invalid_argument for other image types and thresholds outside [0, 255].
void DetectFast9(const cv::Mat& gray, int threshold, std::vector<cv::KeyPoint>* keypoints);

// Whether DetectFast9 runs its own vector code on this CPU (false: it calls cv::FAST).
bool Fast9IsVectorized();

}  // namespace mfvins
