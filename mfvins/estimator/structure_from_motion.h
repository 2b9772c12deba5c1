#pragma once
// Structure from motion over the initialization window on one camera (the front camera,
// paper section 3.1.3), on bearing vectors so rays past 90 deg count:
//   1. the earliest frame that shares enough features with the newest one at enough
//      parallax (rotation-compensated) becomes the reference; their relative pose comes
//      from RANSAC on bearings (OpenGV, 5-point) refined non-linearly, baseline set to 1;
//   2. shared points are triangulated; every other frame is registered by absolute pose on
//      bearings (P3P + RANSAC, then non-linear refinement) and triangulates its new points;
//   3. bundle adjustment over all frames and points on the unit-sphere residual, with the
//      reference frame fixed and the newest frame's distance to it held (the gauge).
// Poses come back in the frame of window frame 0, up to one scale.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mfvins/geometry/se3.h"

namespace mfvins {

// Point (in the world of the poses) seen along bearings f_k from cameras T_w_c[k]:
// linear triangulation on the sphere (cross-product constraints), nothing if the rays are
// near parallel or the point lies behind any of them.
std::optional<Vec3> TriangulateBearings(const std::vector<SE3>& T_w_c,
                                        const std::vector<Vec3>& bearings,
                                        double min_parallax_rad = 0.5 * M_PI / 180.0);

struct SfmOptions {
  int min_shared = 30;                  // features shared by the reference and newest frame
  double min_parallax_deg = 2.0;        // median rotation-compensated parallax
  double ransac_threshold_rad = 0.004;  // ~0.8 px on the default lens
  double sigma_rad = 1.0 / 196.0;       // bundle adjustment noise
};

struct SfmResult {
  bool ok = false;
  std::string why;
  int reference = -1;
  std::vector<SE3> T_c0_c;          // per frame, camera in the frame of window frame 0
  std::map<uint64_t, Vec3> points;  // in the same frame, same scale
};

// observations[k]: feature id -> unit bearing in frame k.
SfmResult SolveStructureFromMotion(const std::vector<std::map<uint64_t, Vec3>>& observations,
                                   const SfmOptions& options = {});

}  // namespace mfvins
