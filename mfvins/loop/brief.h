#pragma once
// BRIEF binary descriptors (Calonder et al.): 256 intensity comparisons between pixel pairs
// of a 31x31 patch of the Gaussian-smoothed image, the pairs drawn once from an isotropic
// Gaussian around the centre (sigma = 31/5) by a fixed seed, so every build and every run
// describes a corner the same way. Not rotated: a ground robot revisits a place upright, the
// way the paper's loop closure (after VINS-Mono's DBoW2 BRIEF) expects.

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "mfvins/geometry/so3.h"

namespace mfvins {

using Descriptor = std::array<uint64_t, 4>;  // 256 bits

inline int Hamming(const Descriptor& a, const Descriptor& b) {
  return __builtin_popcountll(a[0] ^ b[0]) + __builtin_popcountll(a[1] ^ b[1]) +
         __builtin_popcountll(a[2] ^ b[2]) + __builtin_popcountll(a[3] ^ b[3]);
}

class BriefExtractor {
 public:
  static constexpr int kHalfPatch = 15;

  BriefExtractor();
  // Smooths an 8-bit (or 16-bit, scaled down) grey image once for Describe().
  cv::Mat Prepare(const cv::Mat& image) const;
  // Descriptors at `px` of a prepared image; `valid[i]` is false where the patch leaves it.
  std::vector<Descriptor> Describe(const cv::Mat& prepared, const std::vector<Vec2>& px,
                                   std::vector<bool>* valid) const;

 private:
  struct Pair {
    int8_t x0, y0, x1, y1;
  };
  std::array<Pair, 256> pattern_;
};

}  // namespace mfvins
