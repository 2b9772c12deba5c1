#include "mfvins/frontend/feature_detector.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "mfvins/frontend/fast9.h"

namespace mfvins {

DetectorType ParseDetectorType(const std::string& name) {
  if (name == "grid_fast" || name == "fast") return DetectorType::kGridFast;
  if (name == "shi_tomasi") return DetectorType::kShiTomasi;
  if (name == "harris") return DetectorType::kHarris;
  throw std::invalid_argument("unknown detector '" + name + "' (grid_fast, shi_tomasi, harris)");
}

std::string DetectorName(DetectorType type) {
  switch (type) {
    case DetectorType::kGridFast:
      return "grid_fast";
    case DetectorType::kShiTomasi:
      return "shi_tomasi";
    default:
      return "harris";
  }
}

namespace {

class GridFastDetector final : public FeatureDetector {
  struct Corner {
    cv::Point2f pt;
    int cell;
    int response;  // the FAST score, 0..255
  };
  struct Scratch {
    int W = -1, H = -1, rows = -1, cols = -1;
    std::vector<int> col_cell, row_cell;  // a column's cell column; a row's first cell
    std::vector<Corner> found;
    std::vector<cv::KeyPoint> kps;
    std::vector<int> order, by_cell, next, start, spare;
  };
  // The indices item(0), ..., item(n - 1) into `found`, strongest first, equal scores in the
  // order given (a counting sort on the score).
  template <class Item>
  static void SortByScore(const std::vector<Corner>& found, Item item, size_t n,
                          std::vector<int>* out) {
    std::array<int, 257> at{};
    for (size_t i = 0; i < n; ++i) ++at[256 - found[item(i)].response];
    for (int r = 0; r < 256; ++r) at[r + 1] += at[r];
    out->resize(n);
    for (size_t i = 0; i < n; ++i) {
      const int idx = item(i);
      (*out)[at[255 - found[idx].response]++] = idx;
    }
  }

 public:
  explicit GridFastDetector(const DetectorOptions& o) : o_(o) {}
  void Detect(const cv::Mat& gray, const cv::Mat& mask, const std::vector<cv::Point2f>& existing,
              int max_total, std::vector<cv::Point2f>* corners) const override {
    const int max_new = max_total - static_cast<int>(existing.size());
    if (max_new <= 0) return;
    const int rows = o_.grid_rows, cols = o_.grid_cols, cells = rows * cols;
    const int W = gray.cols, H = gray.rows;
    auto cell_of = [&](float x, float y) {
      const int cx = std::clamp(static_cast<int>(x * cols / W), 0, cols - 1);
      const int cy = std::clamp(static_cast<int>(y * rows / H), 0, rows - 1);
      return cy * cols + cx;
    };
    std::vector<int> have(cells, 0);
    for (const auto& p : existing) ++have[cell_of(p.x, p.y)];
    const int quota = std::max(1, (max_total + cells - 1) / cells);
    int needing = 0;
    for (int c = 0; c < cells; ++c) needing += have[c] < quota;
    // Candidates per cell. When most cells need corners one whole-image pass is cheaper;
    // when few do (steady tracking), FAST runs on those cells only, grown by the 3-pixel
    // ring the segment test needs. Candidates are kept compact, in the order found.
    // Per thread, kept from call to call: the buffers, and each pixel column's and row's cell
    // (cell_of at whole pixels, which FAST's corners are at).
    thread_local Scratch sc;
    if (sc.W != W || sc.H != H || sc.rows != rows || sc.cols != cols) {
      sc.col_cell.resize(W);
      sc.row_cell.resize(H);
      for (int x = 0; x < W; ++x) sc.col_cell[x] = cell_of(static_cast<float>(x), 0.f);
      for (int y = 0; y < H; ++y) sc.row_cell[y] = cell_of(0.f, static_cast<float>(y));
      sc.W = W, sc.H = H, sc.rows = rows, sc.cols = cols;
    }
    std::vector<Corner>& found = sc.found;
    found.clear();
    auto keep = [&](const cv::KeyPoint& k) {
      const int x = static_cast<int>(k.pt.x), y = static_cast<int>(k.pt.y);
      const int c = sc.row_cell[y] + sc.col_cell[x];
      if (have[c] >= quota) return;
      if (!mask.empty() && !mask.ptr<uchar>(y)[x]) return;
      found.push_back({k.pt, c, std::clamp(static_cast<int>(k.response), 0, 255)});
    };
    std::vector<cv::KeyPoint>& kps = sc.kps;
    if (2 * needing >= cells) {
      DetectFast9(gray, o_.fast_threshold, &kps, o_.fast_kernel);
      for (const auto& k : kps) keep(k);
    } else {
      // Known difference (2026-12-17): on a cell's border row and column the suppression
      // does not see the neighbour across the border (it has no score there), so this pass
      // can keep a corner that a whole-image pass suppresses. Growing the cells by 4 pixels
      // removes it, and moved the omni smoke run's first window from 0.37 to 1.40 degrees of
      // gravity error (docs/results.md, "Grid FAST's selection"): the initialization is what
      // is fragile, and that change waits for it.
      for (int c = 0; c < cells; ++c) {
        if (have[c] >= quota) continue;
        const int cx = c % cols, cy = c / cols;
        const int x0 = cx * W / cols, x1 = (cx + 1) * W / cols, y0 = cy * H / rows,
                  y1 = (cy + 1) * H / rows;
        const int gx0 = std::max(0, x0 - 3), gy0 = std::max(0, y0 - 3);
        const int gx1 = std::min(W, x1 + 3), gy1 = std::min(H, y1 + 3);
        DetectFast9(gray(cv::Rect(gx0, gy0, gx1 - gx0, gy1 - gy0)), o_.fast_threshold, &kps,
                    o_.fast_kernel);
        for (cv::KeyPoint k : kps) {
          k.pt.x += gx0;
          k.pt.y += gy0;
          if (k.pt.x >= x0 && k.pt.x < x1 && k.pt.y >= y0 && k.pt.y < y1) keep(k);
        }
      }
    }
    // Cell by cell, each takes its strongest corners up to its quota while the budget lasts;
    // the budget a cell could not use goes to the strongest corners left over. Equal FAST
    // scores go in the order found (raster order; among the leftovers, cell by cell), so the
    // selection is std::stable_sort's, done here by counting sorts on the 8-bit score.
    const size_t n = found.size();
    std::vector<int>& order = sc.order;
    std::vector<int>& by_cell = sc.by_cell;  // grouped by cell, each strongest first
    std::vector<int>& next = sc.next;
    std::vector<int>& start = sc.start;
    std::vector<int>& spare = sc.spare;
    by_cell.resize(n);
    SortByScore(
        found, [](size_t i) { return static_cast<int>(i); }, n, &order);
    next.assign(cells + 1, 0);
    for (const Corner& k : found) ++next[k.cell + 1];
    for (int c = 0; c < cells; ++c) next[c + 1] += next[c];
    start = next;
    for (const int i : order) by_cell[next[found[i].cell]++] = i;
    spare.clear();
    int taken = 0;
    for (int c = 0; c < cells; ++c) {
      const int need = quota - have[c];
      for (int k = start[c], m = 0; k < start[c + 1]; ++k, ++m) {
        if (m < need && taken < max_new) {
          corners->push_back(found[by_cell[k]].pt);
          ++taken;
        } else {
          spare.push_back(by_cell[k]);
        }
      }
    }
    if (taken < max_new && !spare.empty()) {
      SortByScore(
          found, [&](size_t i) { return spare[i]; }, spare.size(), &order);
      for (size_t i = 0; i < order.size() && taken < max_new; ++i, ++taken)
        corners->push_back(found[order[i]].pt);
    }
  }

 private:
  DetectorOptions o_;
};

class GoodFeaturesDetector final : public FeatureDetector {
 public:
  GoodFeaturesDetector(const DetectorOptions& o, bool harris) : o_(o), harris_(harris) {}
  void Detect(const cv::Mat& gray, const cv::Mat& mask, const std::vector<cv::Point2f>& existing,
              int max_total, std::vector<cv::Point2f>* corners) const override {
    const int max_new = max_total - static_cast<int>(existing.size());
    if (max_new <= 0) return;
    std::vector<cv::Point2f> found;
    cv::goodFeaturesToTrack(gray, found, max_new, o_.quality_level, o_.min_distance, mask, 3,
                            harris_, 0.04);
    corners->insert(corners->end(), found.begin(), found.end());
  }

 private:
  DetectorOptions o_;
  bool harris_;
};

}  // namespace

std::unique_ptr<FeatureDetector> MakeFeatureDetector(const DetectorOptions& o) {
  if (o.type == DetectorType::kGridFast) return std::make_unique<GridFastDetector>(o);
  return std::make_unique<GoodFeaturesDetector>(o, o.type == DetectorType::kHarris);
}

double FastCornerDensity(const cv::Mat& gray, const cv::Mat& mask, int threshold) {
  if (mask.size() != gray.size() || mask.type() != CV_8U)
    throw std::invalid_argument("FastCornerDensity: the mask must be 8-bit and the image's size");
  const int area = cv::countNonZero(mask);
  if (area == 0) return 0.0;
  std::vector<cv::KeyPoint> kps;
  DetectFast9(gray, threshold, &kps);
  int inside = 0;
  for (const cv::KeyPoint& k : kps) inside += mask.at<uchar>(cvRound(k.pt.y), cvRound(k.pt.x)) != 0;
  return 1e4 * inside / area;
}

}  // namespace mfvins
