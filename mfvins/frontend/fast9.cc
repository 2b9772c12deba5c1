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
constexpr int kLanes256 = 32, kLanes512 = 64;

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

// The 16 arcs in groups of four, k = 0, 4, 8, 12: arcs k..k+3 share the ring pixels
// A = r[k+3..k+8], and each adds three of s = (r[k], r[k+1], r[k+2], r[k+9], r[k+10], r[k+11]),
// the arcs of three in s. Across two neighbouring arcs of three the middle pair is shared
// again, so with p[j] = In(r[j], r[j+1]) for odd j (lattice identities, exact on integers):
//   Across(arcs k..k+3) = In(A, Across(In(p[k+1], Across(r[k], r[k+9])),
//                                      In(p[k+9], Across(r[k+2], r[k+11])))),
//   A = In(p[k+3], p[k+5], p[k+7]).
// 43 operations against 79 for every arc on its own.
template <bool kBright>
__attribute__((target("avx2"))) inline __m256i ArcExtreme(const __m256i (&r)[16]) {
  __m256i p[16];
#pragma GCC unroll 8
  for (int j = 1; j < 16; j += 2) p[j] = In<kBright>(r[j], r[(j + 1) & 15]);
  __m256i best;
#pragma GCC unroll 4
  for (int k = 0; k < 16; k += 4) {
    const __m256i a = In<kBright>(In<kBright>(p[k + 3], p[(k + 5) & 15]), p[(k + 7) & 15]);
    const __m256i e0 = In<kBright>(p[k + 1], Across<kBright>(r[k], r[(k + 9) & 15]));
    const __m256i e1 = In<kBright>(p[(k + 9) & 15], Across<kBright>(r[k + 2], r[(k + 11) & 15]));
    const __m256i g = In<kBright>(a, Across<kBright>(e0, e1));
    best = k == 0 ? g : Across<kBright>(best, g);
  }
  return best;
}

// Emits the corners of score row `mid` (scores of the rows above and below beside it) that
// beat all eight neighbours, in column order. Only the blocks of 32 columns listed in
// `blocks` (their first columns, rising) hold scores.
__attribute__((target("avx2"))) void SuppressRowAvx2(const uint8_t* above, const uint8_t* mid,
                                                     const uint8_t* below,
                                                     const std::vector<int>& blocks, int y, int W,
                                                     std::vector<cv::KeyPoint>* out) {
  const __m256i zero = _mm256_setzero_si256();
  for (const int x : blocks) {
    const int j = std::min(x, W - 3 - kLanes256);
    const __m256i s = Load(mid + j);
    // A lane is kept when its score is above its neighbours' largest, which s - n = 0
    // (saturated) denies; that also takes lanes without a score (s = 0) out.
    __m256i n = _mm256_max_epu8(Load(above + j), Load(below + j));
    for (const uint8_t* r : {above, mid, below})
      n = _mm256_max_epu8(n, _mm256_max_epu8(Load(r + j - 1), Load(r + j + 1)));
    const __m256i beaten = _mm256_cmpeq_epi8(_mm256_subs_epu8(s, n), zero);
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
__attribute__((target("avx2"))) void ScoreRowAvx2(const uint8_t* row,
                                                  const std::array<long, 16>& off, int W, uint8_t t,
                                                  std::vector<Candidate>* cand, uint8_t* score,
                                                  std::vector<int>* scored) {
  const __m256i tv = _mm256_set1_epi8(static_cast<char>(t));
  const __m256i one = _mm256_set1_epi8(1);
  const __m256i zero = _mm256_setzero_si256();
  // First the rejection on the compass pixels (0, 4, 8, 12) for every block, without a
  // branch on its outcome: every 9-arc holds two neighbouring ones. Each polarity is
  // rejected on its own: one that no lane can pass adds nothing to the score of the other.
  const size_t blocks = static_cast<size_t>((W - 6 + kLanes256 - 1) / kLanes256);
  if (cand->size() < blocks) cand->resize(blocks);
  Candidate* list = cand->data();
  int n = 0;
  for (int x = 3; x < W - 3; x += kLanes256) {
    const int j = std::min(x, W - 3 - kLanes256);  // the last block overlaps the one before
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
    const int j = std::min(b.x, W - 3 - kLanes256);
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

// The same on 64 lanes with AVX-512BW: comparisons give mask registers, so the tests for a
// block and the score's corner lanes need no vector compare and test. These functions follow
// the AVX2 ones above step for step. They are not one template because GCC sets the
// instruction set per function (the target attribute), not per instantiation, and a call
// across targets is not inlined.
#define MFVINS_AVX512 __attribute__((target("avx512f,avx512bw")))
MFVINS_AVX512 inline __m512i Load64(const uint8_t* p) { return _mm512_loadu_si512(p); }
template <bool kBright>
MFVINS_AVX512 inline __m512i In64(__m512i a, __m512i b) {
  if constexpr (kBright) return _mm512_min_epu8(a, b);
  return _mm512_max_epu8(a, b);
}
template <bool kBright>
MFVINS_AVX512 inline __m512i Across64(__m512i a, __m512i b) {
  if constexpr (kBright) return _mm512_max_epu8(a, b);
  return _mm512_min_epu8(a, b);
}
// ArcExtreme's grouping, on 64 lanes.
template <bool kBright>
MFVINS_AVX512 inline __m512i ArcExtreme64(const __m512i (&r)[16]) {
  __m512i p[16];
#pragma GCC unroll 8
  for (int j = 1; j < 16; j += 2) p[j] = In64<kBright>(r[j], r[(j + 1) & 15]);
  __m512i best;
#pragma GCC unroll 4
  for (int k = 0; k < 16; k += 4) {
    const __m512i a = In64<kBright>(In64<kBright>(p[k + 3], p[(k + 5) & 15]), p[(k + 7) & 15]);
    const __m512i e0 = In64<kBright>(p[k + 1], Across64<kBright>(r[k], r[(k + 9) & 15]));
    const __m512i e1 =
        In64<kBright>(p[(k + 9) & 15], Across64<kBright>(r[k + 2], r[(k + 11) & 15]));
    const __m512i g = In64<kBright>(a, Across64<kBright>(e0, e1));
    best = k == 0 ? g : Across64<kBright>(best, g);
  }
  return best;
}

MFVINS_AVX512 void ScoreRowAvx512(const uint8_t* row, const std::array<long, 16>& off, int W,
                                  uint8_t t, std::vector<Candidate>* cand, uint8_t* score,
                                  std::vector<int>* scored) {
  const __m512i tv = _mm512_set1_epi8(static_cast<char>(t));
  const __m512i one = _mm512_set1_epi8(1);
  const size_t blocks = static_cast<size_t>((W - 6 + kLanes512 - 1) / kLanes512);
  if (cand->size() < blocks) cand->resize(blocks);
  Candidate* list = cand->data();
  int n = 0;
  for (int x = 3; x < W - 3; x += kLanes512) {
    const int j = std::min(x, W - 3 - kLanes512);
    const uint8_t* p = row + j;
    const __m512i c = Load64(p);
    const __m512i r0 = Load64(p + off[0]), r4 = Load64(p + off[4]), r8 = Load64(p + off[8]),
                  r12 = Load64(p + off[12]);
    const __m512i bright_in = _mm512_min_epu8(_mm512_max_epu8(r0, r8), _mm512_max_epu8(r4, r12));
    const __m512i dark_in = _mm512_max_epu8(_mm512_min_epu8(r0, r8), _mm512_min_epu8(r4, r12));
    list[n] = {x, _mm512_cmpgt_epu8_mask(bright_in, _mm512_adds_epu8(c, tv)) != 0,
               _mm512_cmplt_epu8_mask(dark_in, _mm512_subs_epu8(c, tv)) != 0};
    n += list[n].bright | list[n].dark;
  }
  for (int k = 0; k < n; ++k) {
    const Candidate& b = list[k];
    const int j = std::min(b.x, W - 3 - kLanes512);
    const uint8_t* p = row + j;
    const __m512i c = Load64(p);
    __m512i ring[16];
#pragma GCC unroll 16
    for (int q = 0; q < 16; ++q) ring[q] = Load64(p + off[q]);
    __m512i best = _mm512_setzero_si512();
    if (b.bright) best = _mm512_subs_epu8(ArcExtreme64<true>(ring), c);
    if (b.dark) best = _mm512_max_epu8(best, _mm512_subs_epu8(c, ArcExtreme64<false>(ring)));
    const __mmask64 corner = _mm512_cmpgt_epu8_mask(best, tv);
    _mm512_storeu_si512(score + j, _mm512_maskz_sub_epi8(corner, best, one));
    if (corner) scored->push_back(b.x);
  }
}

MFVINS_AVX512 void SuppressRowAvx512(const uint8_t* above, const uint8_t* mid, const uint8_t* below,
                                     const std::vector<int>& blocks, int y, int W,
                                     std::vector<cv::KeyPoint>* out) {
  for (const int x : blocks) {
    const int j = std::min(x, W - 3 - kLanes512);
    const __m512i s = Load64(mid + j);
    // Kept where above the neighbours' largest score (so lanes without a score lose too).
    __m512i n = _mm512_max_epu8(Load64(above + j), Load64(below + j));
    for (const uint8_t* r : {above, mid, below})
      n = _mm512_max_epu8(n, _mm512_max_epu8(Load64(r + j - 1), Load64(r + j + 1)));
    const __mmask64 beaten = _mm512_cmple_epu8_mask(s, n);
    uint64_t kept = ~static_cast<uint64_t>(beaten) & (~uint64_t{0} << (x - j));
    while (kept) {
      const int i = j + __builtin_ctzll(kept);
      kept &= kept - 1;
      out->emplace_back(static_cast<float>(i), static_cast<float>(y), 7.f, -1.f,
                        static_cast<float>(mid[i]));
    }
  }
}
#undef MFVINS_AVX512

// The rows of the image, for a kernel of kL lanes: its ScoreRow and SuppressRow.
template <int kL, auto ScoreRow, auto SuppressRow>
void DetectRows(const cv::Mat& gray, int threshold, std::vector<cv::KeyPoint>* out) {
  const int W = gray.cols, H = gray.rows;
  const uint8_t t = static_cast<uint8_t>(threshold);
  std::array<long, 16> off;
  for (int k = 0; k < 16; ++k) off[k] = kRing[k][1] * static_cast<long>(gray.step) + kRing[k][0];
  // Three score rows (y - 2, y - 1, y), zero outside [3, H - 3) x [3, W - 3), and the blocks
  // of each that hold a score.
  // Kept from call to call (per thread): the detector runs on every camera every frame.
  thread_local std::vector<uint8_t> buf;
  thread_local std::array<std::vector<int>, 3> scored;
  thread_local std::vector<Candidate> cand;
  buf.assign(3 * static_cast<size_t>(W), 0);
  for (auto& s : scored) s.clear();
  auto row_of = [&](int y) { return buf.data() + static_cast<size_t>(y % 3) * W; };
  for (int y = 3; y <= H - 3; ++y) {
    uint8_t* cur = row_of(y);
    std::vector<int>& cur_scored = scored[y % 3];
    // Only the blocks scored last time can hold a nonzero score.
    for (const int x : cur_scored) std::memset(cur + std::min(x, W - 3 - kL), 0, kL);
    cur_scored.clear();
    if (y < H - 3) ScoreRow(gray.ptr<uint8_t>(y), off, W, t, &cand, cur, &cur_scored);
    if (y - 1 >= 3)
      SuppressRow(row_of(y - 2), row_of(y - 1), cur, scored[(y - 1) % 3], y - 1, W, out);
  }
}

bool HaveAvx512() {
  static const bool have = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw");
  return have;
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
#ifdef MFVINS_FAST9_X86
    case Fast9Kernel::kAvx2:
      return HaveAvx2();
    case Fast9Kernel::kAvx512:
      return HaveAvx512();
#endif
    default:
      return false;
  }
}

Fast9Kernel ParseFast9Kernel(const std::string& name) {
  if (name == "auto") return Fast9Kernel::kAuto;
  if (name == "avx2") return Fast9Kernel::kAvx2;
  if (name == "avx512") return Fast9Kernel::kAvx512;
  if (name == "opencv") return Fast9Kernel::kOpenCv;
  throw std::invalid_argument("unknown FAST-9 kernel '" + name + "' (auto, avx2, avx512, opencv)");
}

const char* Fast9KernelName(Fast9Kernel k) {
  switch (k) {
    case Fast9Kernel::kAvx2:
      return "AVX2";
    case Fast9Kernel::kAvx512:
      return "AVX-512";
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
  if (kernel != Fast9Kernel::kOpenCv && gray.rows >= 7) {
    const bool wide =
        kernel == Fast9Kernel::kAvx512 || (kernel == Fast9Kernel::kAuto && HaveAvx512());
    if (wide && gray.cols >= kLanes512 + 6) {
      DetectRows<kLanes512, ScoreRowAvx512, SuppressRowAvx512>(gray, threshold, keypoints);
      return;
    }
    if (HaveAvx2() && gray.cols >= kLanes256 + 6) {
      DetectRows<kLanes256, ScoreRowAvx2, SuppressRowAvx2>(gray, threshold, keypoints);
      return;
    }
  }
#endif
  cv::FAST(gray, *keypoints, threshold, true);
}

}  // namespace mfvins
