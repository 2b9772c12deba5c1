#include "mfvins/frontend/feature_detector.h"

#include <algorithm>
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
    struct Corner {
      cv::Point2f pt;
      int cell;
      int response;  // the FAST score, 0..255
    };
    std::vector<Corner> found;
    auto keep = [&](const cv::KeyPoint& k) {
      const int c = cell_of(k.pt.x, k.pt.y);
      if (have[c] >= quota) return;
      if (!mask.empty() && !mask.at<uchar>(static_cast<int>(k.pt.y), static_cast<int>(k.pt.x)))
        return;
      found.push_back({k.pt, c, std::clamp(static_cast<int>(k.response), 0, 255)});
    };
    std::vector<cv::KeyPoint> kps;
    if (2 * needing >= cells) {
      DetectFast9(gray, o_.fast_threshold, &kps, o_.fast_kernel);
      found.reserve(kps.size());
      for (const auto& k : kps) keep(k);
    } else {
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
    // Grouped by cell, each cell's candidates in the order found (a stable counting sort),
    // as keys: the response above, the candidate's index below.
    std::vector<int> start(cells + 1, 0);
    for (const Corner& k : found) ++start[k.cell + 1];
    for (int c = 0; c < cells; ++c) start[c + 1] += start[c];
    std::vector<uint64_t> by_cell(found.size());
    {
      std::vector<int> next(start.begin(), start.end() - 1);
      for (size_t i = 0; i < found.size(); ++i)
        by_cell[next[found[i].cell]++] = static_cast<uint64_t>(found[i].response) << 32 | i;
    }
    // Cell by cell, each takes its strongest corners up to its quota while the budget lasts.
    // The order among equal responses is std::sort's: the comparison sees the response only.
    // (A selection that breaks ties another way changes which corners are kept, and on
    // 2026-12-17 that alone moved the first window's scale on driving_case1_smoke from 0.5 %
    // to 10 %: see docs/results.md.)
    const auto stronger = [](uint64_t a, uint64_t b) { return (a >> 32) > (b >> 32); };
    const auto point = [&](uint64_t key) { return found[key & 0xFFFFFFFFu].pt; };
    std::vector<uint64_t> spare;
    int taken = 0;
    for (int c = 0; c < cells; ++c) {
      const auto first = by_cell.begin() + start[c], last = by_cell.begin() + start[c + 1];
      std::sort(first, last, stronger);
      const int need = quota - have[c];
      int i = 0;
      for (auto it = first; it != last; ++it, ++i) {
        if (i < need && taken < max_new) {
          corners->push_back(point(*it));
          ++taken;
        } else {
          spare.push_back(*it);
        }
      }
    }
    // Budget a cell could not use goes to the strongest spare corners elsewhere.
    std::sort(spare.begin(), spare.end(), stronger);
    for (size_t i = 0; i < spare.size() && taken < max_new; ++i, ++taken)
      corners->push_back(point(spare[i]));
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

}  // namespace mfvins
