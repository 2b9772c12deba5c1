#pragma once
// Corner detectors behind one interface, chosen by config (paper section 4.1.1, Table 3):
//   grid_fast:  FAST per cell of an N x M grid, each cell keeping its strongest corners up
//               to a quota, cells already full of tracks skipped: even coverage at less
//               than FAST's whole-image cost (the paper's detector).
//   shi_tomasi: OpenCV goodFeaturesToTrack with a minimum distance (VINS-Mono's detector).
//   harris:     the same with the Harris response (the MCVIO/VPI-Harris row).
// All respect a mask (0 = do not detect): the lens border and existing tracks.

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "mfvins/frontend/fast9.h"

namespace mfvins {

enum class DetectorType { kGridFast, kShiTomasi, kHarris };
DetectorType ParseDetectorType(const std::string& name);  // grid_fast | shi_tomasi | harris
std::string DetectorName(DetectorType type);

struct DetectorOptions {
  DetectorType type = DetectorType::kGridFast;
  int grid_rows = 4;        // N
  int grid_cols = 8;        // M
  int fast_threshold = 20;  // intensity difference of the FAST segment test
  // FAST-9 code (all give the same corners): auto = the widest vector code the CPU has.
  Fast9Kernel fast_kernel = Fast9Kernel::kAuto;
  double quality_level = 0.01;  // Shi-Tomasi / Harris relative response threshold
  double min_distance = 20.0;   // [px] between new corners (Shi-Tomasi / Harris)
};

class FeatureDetector {
 public:
  virtual ~FeatureDetector() = default;
  // Appends new corners where mask != 0 so that, with the `existing` tracked features,
  // there are at most max_total. Grid FAST gives every cell an equal share of max_total and
  // runs only in cells whose tracks fall short of it; the others scan the whole image.
  virtual void Detect(const cv::Mat& gray, const cv::Mat& mask,
                      const std::vector<cv::Point2f>& existing, int max_total,
                      std::vector<cv::Point2f>* corners) const = 0;
};

std::unique_ptr<FeatureDetector> MakeFeatureDetector(const DetectorOptions& options);

// FAST-9 corners (non-maximum suppressed, the grid detector's segment test at `threshold`)
// per 10,000 pixels where mask != 0: how much corner texture an image offers the detector,
// comparable across cameras, resolutions and datasets. 0 for an empty mask.
double FastCornerDensity(const cv::Mat& gray, const cv::Mat& mask, int threshold);

}  // namespace mfvins
