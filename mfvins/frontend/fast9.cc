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

// Whether any lane of a is above the same lane of b.
__attribute__((target("avx2"))) inline bool AnyAbove(__m256i a, __m256i b) {
  const __m256i excess = _mm256_subs_epu8(a, b);
  return !_mm256_testz_si256(excess, excess);
}

// Per lane, over the 16 arcs of 9 ring pixels r[0..15]: with kBright the largest arc
// minimum, else the smallest arc maximum. The brighter (darker) difference of a 9-arc to the
// centre is its minimum (maximum) less the centre (the centre less it), saturated at 0: the
// score of either polarity is one saturated subtraction from these.
// Within an arc the polarity's weakest pixel (min for bright), across arcs the best.
template <bool kBright>
__attribute__((target("avx2"))) inline __m256i In(__m256i a, __m256i b) {
  if constexpr (kBright) return _mm256_min_epu8(a, b);
  return _mm256_max_epu8(a, b);
}
template <bool kBright>
__attribute__((target("avx2"))) inline __m256i Across(__m256i a, __m256i b) {
  if constexpr (kBright) return _mm256_max_epu8(a, b);
  return _mm256_min_epu8(a, b);
}

template <bool kBright>
__attribute__((target("avx2"))) inline __m256i ArcExtreme(const __m256i (&r)[16]) {
  __m256i pair[16], quad[16];
#pragma GCC unroll 16
  for (int k = 0; k < 16; ++k) pair[k] = In<kBright>(r[k], r[(k + 1) & 15]);
#pragma GCC unroll 16
  for (int k = 0; k < 16; ++k) quad[k] = In<kBright>(pair[k], pair[(k + 2) & 15]);
  __m256i best = In<kBright>(In<kBright>(quad[0], quad[4]), r[8]);
#pragma GCC unroll 15
  for (int k = 1; k < 16; ++k)
    best = Across<kBright>(best,
                           In<kBright>(In<kBright>(quad[k], quad[(k + 4) & 15]), r[(k + 8) & 15]));
  return best;
}

// Emits the corners of score row `mid` (scores of the rows above and below beside it) that
// beat all eight neighbours, in column order. Only the blocks of 32 columns listed in
// `blocks` (their first columns, rising) hold scores.
__attribute__((target("avx2"))) void SuppressRow(const uint8_t* above, const uint8_t* mid,
                                                 const uint8_t* below,
                                                 const std::vector<int>& blocks, int y, int W,
                                                 std::vector<cv::KeyPoint>* out) {
  const __m256i zero = _mm256_setzero_si256();
  for (const int x : blocks) {
    const int j = std::min(x, W - 3 - kLanes);
    const __m256i s = Load(mid + j);
    const __m256i none = _mm256_cmpeq_epi8(s, zero);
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

// A block of one row that may hold a corner: its first column and which polarities passed
// the compass rejection.
struct Candidate {
  int x;
  bool bright, dark;
};

// Scores of one image row, columns [3, W - 3): 0 where the pixel is no corner. `scored` gets
// the blocks that hold a nonzero score; blocks not listed are left as they were (zero).
__attribute__((target("avx2"))) void ScoreRow(const uint8_t* row, const std::array<long, 16>& off,
                                              int W, uint8_t t, std::vector<Candidate>* cand,
                                              uint8_t* score, std::vector<int>* scored) {
  const __m256i tv = _mm256_set1_epi8(static_cast<char>(t));
  const __m256i one = _mm256_set1_epi8(1);
  const __m256i zero = _mm256_setzero_si256();
  // First the rejection on the compass pixels (0, 4, 8, 12) for every block, without a
  // branch on its outcome: every 9-arc holds two neighbouring ones. Each polarity is
  // rejected on its own: one that no lane can pass adds nothing to the score of the other.
  const size_t blocks = static_cast<size_t>((W - 6 + kLanes - 1) / kLanes);
  if (cand->size() < blocks) cand->resize(blocks);
  Candidate* list = cand->data();
  int n = 0;
  for (int x = 3; x < W - 3; x += kLanes) {
    const int j = std::min(x, W - 3 - kLanes);  // the last block overlaps the one before
    const uint8_t* p = row + j;
    const __m256i c = Load(p);
    const __m256i r0 = Load(p + off[0]), r4 = Load(p + off[4]), r8 = Load(p + off[8]),
                  r12 = Load(p + off[12]);
    // Two neighbouring compass pixels out of four, (0 or 8) and (4 or 12), above c + t
    // (saturated: nothing is above 255) or below c - t.
    const __m256i bright_in = _mm256_min_epu8(_mm256_max_epu8(r0, r8), _mm256_max_epu8(r4, r12));
    const __m256i dark_in = _mm256_max_epu8(_mm256_min_epu8(r0, r8), _mm256_min_epu8(r4, r12));
    list[n] = {x, AnyAbove(bright_in, _mm256_adds_epu8(c, tv)),
               AnyAbove(_mm256_subs_epu8(c, tv), dark_in)};
    n += list[n].bright | list[n].dark;
  }
  for (int k = 0; k < n; ++k) {
    const Candidate& b = list[k];
    const int j = std::min(b.x, W - 3 - kLanes);
    const uint8_t* p = row + j;
    const __m256i c = Load(p);
    __m256i ring[16];
#pragma GCC unroll 16
    for (int q = 0; q < 16; ++q) ring[q] = Load(p + off[q]);
    __m256i best = zero;
    if (b.bright) best = _mm256_subs_epu8(ArcExtreme<true>(ring), c);
    if (b.dark) best = _mm256_max_epu8(best, _mm256_subs_epu8(c, ArcExtreme<false>(ring)));
    // Corner where best > t; its score is best - 1 (best >= t + 1 >= 1, no wrap).
    const __m256i not_corner = _mm256_cmpeq_epi8(_mm256_subs_epu8(best, tv), zero);
    const __m256i s = _mm256_andnot_si256(not_corner, _mm256_sub_epi8(best, one));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(score + j), s);
    if (!_mm256_testz_si256(s, s)) scored->push_back(b.x);
  }
}

void DetectAvx2(const cv::Mat& gray, int threshold, std::vector<cv::KeyPoint>* out) {
  const int W = gray.cols, H = gray.rows;
  const uint8_t t = static_cast<uint8_t>(threshold);
  std::array<long, 16> off;
  for (int k = 0; k < 16; ++k) off[k] = kRing[k][1] * static_cast<long>(gray.step) + kRing[k][0];
  // Three score rows (y - 2, y - 1, y), zero outside [3, H - 3) x [3, W - 3), and the blocks
  // of each that hold a score.
  std::vector<uint8_t> buf(3 * static_cast<size_t>(W), 0);
  std::array<std::vector<int>, 3> scored;
  std::vector<Candidate> cand;
  auto row_of = [&](int y) { return buf.data() + static_cast<size_t>(y % 3) * W; };
  for (int y = 3; y <= H - 3; ++y) {
    uint8_t* cur = row_of(y);
    std::vector<int>& cur_scored = scored[y % 3];
    // Only the blocks scored last time can hold a nonzero score.
    for (const int x : cur_scored) std::memset(cur + std::min(x, W - 3 - kLanes), 0, kLanes);
    cur_scored.clear();
    if (y < H - 3) ScoreRow(gray.ptr<uint8_t>(y), off, W, t, &cand, cur, &cur_scored);
    if (y - 1 >= 3)
      SuppressRow(row_of(y - 2), row_of(y - 1), cur, scored[(y - 1) % 3], y - 1, W, out);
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
