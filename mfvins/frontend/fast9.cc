#include "mfvins/frontend/fast9.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <opencv2/features2d.hpp>
#include <stdexcept>
#include <string>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define MFVINS_FAST9_X86 1
#endif

namespace mfvins {
namespace {

// The ring in circular order, as (dx, dy), starting straight up; compass pixels at 0, 4, 8, 12.
constexpr int kRing[16][2] = {{0, -3}, {1, -3},  {2, -2},  {3, -1}, {3, 0},  {3, 1},
                              {2, 2},  {1, 3},   {0, 3},   {-1, 3}, {-2, 2}, {-3, 1},
                              {-3, 0}, {-3, -1}, {-2, -2}, {-1, -3}};
constexpr int kLanes = 32;

#ifdef MFVINS_FAST9_X86
__attribute__((target("avx2"))) inline __m256i Load(const uint8_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

// One ring pixel's saturated differences to the centres c: brighter and darker.
__attribute__((target("avx2"))) inline void LoadRing(const uint8_t* p, __m256i c, long off,
                                                     __m256i* brighter, __m256i* darker) {
  const __m256i r = Load(p + off);
  *brighter = _mm256_subs_epu8(r, c);
  *darker = _mm256_subs_epu8(c, r);
}

// Whether any lane of m is above t.
__attribute__((target("avx2"))) inline bool Above(__m256i m, __m256i t) {
  const __m256i excess = _mm256_subs_epu8(m, t);
  return !_mm256_testz_si256(excess, excess);
}

// Per lane: the best arc minimum of one polarity's saturated differences a[0..15].
__attribute__((target("avx2"))) inline __m256i BestArc(const __m256i (&a)[16]) {
  __m256i pair[16], quad[16];
#pragma GCC unroll 16
  for (int k = 0; k < 16; ++k) pair[k] = _mm256_min_epu8(a[k], a[(k + 1) & 15]);
#pragma GCC unroll 16
  for (int k = 0; k < 16; ++k) quad[k] = _mm256_min_epu8(pair[k], pair[(k + 2) & 15]);
  __m256i best = _mm256_setzero_si256();
#pragma GCC unroll 16
  for (int k = 0; k < 16; ++k) {
    const __m256i eight = _mm256_min_epu8(quad[k], quad[(k + 4) & 15]);
    best = _mm256_max_epu8(best, _mm256_min_epu8(eight, a[(k + 8) & 15]));
  }
  return best;
}

// Emits the corners of score row `mid` (scores of the rows above and below beside it) that
// beat all eight neighbours, in column order, 32 columns at a time.
__attribute__((target("avx2"))) void SuppressRow(const uint8_t* above, const uint8_t* mid,
                                                 const uint8_t* below, int y, int W,
                                                 std::vector<cv::KeyPoint>* out) {
  const __m256i zero = _mm256_setzero_si256();
  for (int x = 3; x < W - 3; x += kLanes) {
    const int j = std::min(x, W - 3 - kLanes);
    const __m256i s = Load(mid + j);
    const __m256i none = _mm256_cmpeq_epi8(s, zero);
    if (_mm256_movemask_epi8(none) == -1) continue;
    // Lanes where some neighbour n has s - n = 0 (saturated), i.e. s <= n, lose.
    __m256i beaten = none;
    for (const uint8_t* r : {above, mid, below}) {
      beaten =
          _mm256_or_si256(beaten, _mm256_cmpeq_epi8(_mm256_subs_epu8(s, Load(r + j - 1)), zero));
      beaten =
          _mm256_or_si256(beaten, _mm256_cmpeq_epi8(_mm256_subs_epu8(s, Load(r + j + 1)), zero));
    }
    beaten = _mm256_or_si256(beaten, _mm256_cmpeq_epi8(_mm256_subs_epu8(s, Load(above + j)), zero));
    beaten = _mm256_or_si256(beaten, _mm256_cmpeq_epi8(_mm256_subs_epu8(s, Load(below + j)), zero));
    // Lanes left of x belong to the block before (the last block overlaps it).
    uint32_t kept = ~static_cast<uint32_t>(_mm256_movemask_epi8(beaten)) & (0xFFFFFFFFu << (x - j));
    while (kept) {
      const int i = j + __builtin_ctz(kept);
      kept &= kept - 1;
      out->emplace_back(static_cast<float>(i), static_cast<float>(y), 7.f, -1.f,
                        static_cast<float>(mid[i]));
    }
  }
}

// Scores of one image row, columns [3, W - 3): 0 where the pixel is no corner.
__attribute__((target("avx2"))) void ScoreRow(const uint8_t* row, const std::array<long, 16>& off,
                                              int W, uint8_t t, uint8_t* score) {
  const __m256i tv = _mm256_set1_epi8(static_cast<char>(t));
  const __m256i one = _mm256_set1_epi8(1);
  const __m256i zero = _mm256_setzero_si256();
  for (int x = 3; x < W - 3; x += kLanes) {
    const int j = std::min(x, W - 3 - kLanes);  // the last block overlaps the one before
    const uint8_t* p = row + j;
    const __m256i c = Load(p);
    // Rejection on the compass pixels (0, 4, 8, 12): every 9-arc holds two neighbouring ones.
    // Each polarity is rejected on its own: one that no lane can pass adds nothing to the
    // score of the corners of the other.
    __m256i quick_b = zero, quick_d = zero;
    {
      __m256i cb[4], cd[4];
#pragma GCC unroll 4
      for (int i = 0; i < 4; ++i) LoadRing(p, c, off[4 * i], &cb[i], &cd[i]);
#pragma GCC unroll 4
      for (int i = 0; i < 4; ++i) {
        quick_b = _mm256_max_epu8(quick_b, _mm256_min_epu8(cb[i], cb[(i + 1) & 3]));
        quick_d = _mm256_max_epu8(quick_d, _mm256_min_epu8(cd[i], cd[(i + 1) & 3]));
      }
    }
    bool bright = Above(quick_b, tv), dark = Above(quick_d, tv);
    if (!bright && !dark) continue;
    // Then on the even pixels: every 9-arc holds four consecutive ones.
    {
      __m256i eb[8], ed[8];
#pragma GCC unroll 8
      for (int i = 0; i < 8; ++i) LoadRing(p, c, off[2 * i], &eb[i], &ed[i]);
      __m256i even_b = zero, even_d = zero;
#pragma GCC unroll 8
      for (int i = 0; i < 8; ++i) {
        const int i1 = (i + 1) & 7, i2 = (i + 2) & 7, i3 = (i + 3) & 7;
        even_b = _mm256_max_epu8(even_b, _mm256_min_epu8(_mm256_min_epu8(eb[i], eb[i1]),
                                                         _mm256_min_epu8(eb[i2], eb[i3])));
        even_d = _mm256_max_epu8(even_d, _mm256_min_epu8(_mm256_min_epu8(ed[i], ed[i1]),
                                                         _mm256_min_epu8(ed[i2], ed[i3])));
      }
      bright = bright && Above(even_b, tv);
      dark = dark && Above(even_d, tv);
      if (!bright && !dark) continue;
    }
    // One polarity at a time (the ring is loaded twice, from L1) keeps the vectors in registers.
    __m256i best = zero, diff[16];
    if (bright) {
#pragma GCC unroll 16
      for (int k = 0; k < 16; ++k) diff[k] = _mm256_subs_epu8(Load(p + off[k]), c);
      best = BestArc(diff);
    }
    if (dark) {
#pragma GCC unroll 16
      for (int k = 0; k < 16; ++k) diff[k] = _mm256_subs_epu8(c, Load(p + off[k]));
      best = _mm256_max_epu8(best, BestArc(diff));
    }
    // Corner where best > t; its score is best - 1 (best >= t + 1 >= 1, no wrap).
    const __m256i not_corner = _mm256_cmpeq_epi8(_mm256_subs_epu8(best, tv), zero);
    const __m256i s = _mm256_andnot_si256(not_corner, _mm256_sub_epi8(best, one));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(score + j), s);
  }
}

void DetectAvx2(const cv::Mat& gray, int threshold, std::vector<cv::KeyPoint>* out) {
  const int W = gray.cols, H = gray.rows;
  const uint8_t t = static_cast<uint8_t>(threshold);
  std::array<long, 16> off;
  for (int k = 0; k < 16; ++k) off[k] = kRing[k][1] * static_cast<long>(gray.step) + kRing[k][0];
  // Three score rows (y - 2, y - 1, y), zero outside [3, H - 3) x [3, W - 3).
  std::vector<uint8_t> buf(3 * static_cast<size_t>(W), 0);
  auto row_of = [&](int y) { return buf.data() + static_cast<size_t>(y % 3) * W; };
  for (int y = 3; y <= H - 3; ++y) {
    uint8_t* cur = row_of(y);
    std::memset(cur, 0, W);
    if (y < H - 3) ScoreRow(gray.ptr<uint8_t>(y), off, W, t, cur);
    if (y - 1 >= 3) SuppressRow(row_of(y - 2), row_of(y - 1), cur, y - 1, W, out);
  }
}

bool HaveAvx2() {
  static const bool have = __builtin_cpu_supports("avx2");
  return have;
}
#endif

}  // namespace

bool Fast9KernelAvailable(Fast9Kernel k) {
  switch (k) {
    case Fast9Kernel::kAuto:
    case Fast9Kernel::kOpenCv:
      return true;
    case Fast9Kernel::kAvx2:
#ifdef MFVINS_FAST9_X86
      return HaveAvx2();
#endif
    default:
      return false;
  }
}

const char* Fast9KernelName(Fast9Kernel k) {
  switch (k) {
    case Fast9Kernel::kAvx2:
      return "AVX2";
    case Fast9Kernel::kOpenCv:
      return "cv::FAST";
    default:
      return "auto";
  }
}

bool Fast9IsVectorized() { return Fast9KernelAvailable(Fast9Kernel::kAvx2); }

void DetectFast9(const cv::Mat& gray, int threshold, std::vector<cv::KeyPoint>* keypoints,
                 Fast9Kernel kernel) {
  if (gray.type() != CV_8UC1) throw std::invalid_argument("DetectFast9: needs an 8-bit gray image");
  // OpenCV wraps thresholds outside the intensity range to 8 bits; neither is meaningful.
  if (threshold < 0 || threshold > 255)
    throw std::invalid_argument("DetectFast9: threshold " + std::to_string(threshold) +
                                " is outside [0, 255]");
  if (!Fast9KernelAvailable(kernel))
    throw std::invalid_argument(std::string("DetectFast9: the ") + Fast9KernelName(kernel) +
                                " kernel is not available on this CPU");
  keypoints->clear();
#ifdef MFVINS_FAST9_X86
  // One block of lanes plus the ring on both sides; smaller images are not worth the vectors.
  if (kernel != Fast9Kernel::kOpenCv && HaveAvx2() && gray.cols >= kLanes + 6 && gray.rows >= 7) {
    DetectAvx2(gray, threshold, keypoints);
    return;
  }
#endif
  cv::FAST(gray, *keypoints, threshold, true);
}

}  // namespace mfvins
