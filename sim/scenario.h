#pragma once
// Scenario files (scenarios/*.yaml): the world, the path, the rig and the sensor settings of
// one simulated sequence. Schema (every key is checked; errors name the file and key):
//
//   name: driving_case1
//   description: free text
//   world:            # GarageOptions; all optional
//     seed: 101
//     length: 64      # [m] along x
//     width: 40       # [m] along y
//     height: 2.8
//     pedestrians: 2
//     moving_vehicle: true
//     bay_occupancy: 0.6
//     plain_wall_fraction: 0.35
//   trajectory:       # TrajectoryOptions
//     waypoints: [[x, y], ...]   # [m], required, at least two
//     stops: [3, 5]              # waypoint indices where the robot stops and turns in place
//     length: 136.391            # [m] optional: end after this distance (the paper's length)
//     turn_rate: 0.9             # [rad/s] peak yaw rate of turns in place
//     speed: 1.3                 # [m/s]
//     lateral_accel: 0.5         # [m/s^2]
//     body_height: 0.45          # [m]
//     seed: 7                    # vibration phases
//   duration: 40      # [s], optional: cut the path short (smoke variants)
//   extends: driving_case1.yaml   # optional: start from another scenario (relative to
//                                 # this file) and override name/description/duration/sensor
//   occluder:         # optional: a person walking ahead of the robot the whole way
//     distance: 1.0   # [m] ahead of the IMU, along the heading
//     lateral: 0.0    # [m] to the left
//   rig:              # paths relative to the repository root (or absolute)
//     camchain: config/camchain-imucam.yaml
//     imu: config/imu.yaml
//   faults: {cameras: [...], imu: [...]}   # optional, see sim/faults.h (allowed in variants)
//   sensor:
//     noise_std_dn: 1.5
//     vignetting: 0.2
//     exposure: [1.0, 1.0, 1.0, 1.0]   # brightness per camera
//     exposure_ms: 10   # optional: shutter time, images blurred over it (SensorSettings)
//   calibration_error:   # optional (allowed in variants): see CalibrationError
//     timeshift_ms: [5, -10, 15, 20]
//     rotation_deg: [1, 1, 1, 1]
//     translation_mm: 10
//     seed: 3

#include <string>
#include <vector>

#include "mfvins/io/kalibr_yaml.h"
#include "sim/faults.h"
#include "sim/parking_garage.h"
#include "sim/trajectory.h"

namespace mfvins::sim {

struct SensorSettings {
  float noise_std_dn = 1.5f;
  float vignetting = 0.2f;
  std::vector<float> exposure;
  // The renderer's lens against the calibrated one: its unmodelled radial term at 90 deg [px]
  // (renderer/true_lens.h). 0: the images are rendered through exactly the calibrated model.
  double lens_unmodelled_px = 2.0;
  // The shutter stays open this long around each stamp [ms] (the stamp is the middle of the
  // exposure): the image is the mean over sub-frame instants of the true motion, so it blurs
  // where the camera turns or moves fast. 0: every image at one instant.
  double exposure_ms = 0.0;
  // Sub-frame instants per exposure (odd). 0: as many as keep the image motion between two of
  // them under half a pixel, from the body's turn and travel over the exposure (at 1 m).
  int exposure_samples = 0;
};

// How the calibration handed to MFVINS differs from the rig that rendered the data: a real
// rig is never calibrated exactly (each camera's time offset drifts with its driver and
// exposure, mounts flex). The images are rendered with the true rig (the scenario's camchain);
// `mfvins sim` writes the perturbed calibration beside mav0/ and the true one under truth/.
//   timeshift_ms    per camera [ms], added to its timeshift_cam_imu
//   rotation_deg    per camera: a rotation of that angle about a seeded random axis; or one
//                   value: each camera's rotation drawn with that sigma per axis
//   translation_mm  the same for the camera's position in the body
//   seed            the draws of axes, directions and sigmas (its own stream)
// Empty lists: no error of that kind.
struct CalibrationError {
  std::vector<double> timeshift_ms, rotation_deg, translation_mm;
  uint64_t seed = 1;
  bool empty() const {
    return timeshift_ms.empty() && rotation_deg.empty() && translation_mm.empty();
  }
};

// The calibration a rig is handed under `error` (throws std::invalid_argument when a list
// does not have one value or one per camera).
CameraRig HandedCalibration(const CameraRig& truth, const CalibrationError& error);

struct OccluderOptions {
  bool enabled = false;
  double distance = 1.0;
  double lateral = 0.0;
  double gait_phase = 0.0;  // [rad] of the sideways sway; 0 unless a noise seed redraws it
};

struct Scenario {
  std::string name;
  std::string description;
  std::string file;
  GarageOptions world;
  TrajectoryOptions trajectory;
  double duration = 0.0;  // 0: the whole path
  std::string camchain = "config/camchain-imucam.yaml";
  std::string imu = "config/imu.yaml";
  SensorSettings sensor;
  OccluderOptions occluder;
  FaultPlan faults;
  CalibrationError calibration_error;
  // 0: the noise the world seed gives (every dataset rendered before noise seeds existed).
  // K > 0: the same world, textures and path, with every noise stream redrawn. Set by
  // ApplyNoiseSeed (`--noise-seed K`), never in the scenario file: K is how a sweep repeats a
  // scenario, not part of what the scenario is.
  uint64_t noise_seed = 0;
};

// The seed of one noise stream: `base` itself when noise_seed is 0, else a mix of both
// (splitmix64), so that every K gives independent streams.
uint64_t NoiseSeedFor(uint64_t base, uint64_t noise_seed);

// Redraws what is noise and nothing else: the IMU's white noise, bias walks and initial
// biases, the image read noise, the D455-class depth noise, the vibration phases, the
// walkers' start phases, the occluder's gait phase and the phases of the light's drift and
// flicker. The world (layout, textures, the walkers' routes and speeds, the moving vehicle,
// whose pass beside the robot is part of what a scenario is) and the path stay as they are.
void ApplyNoiseSeed(Scenario* scenario, uint64_t noise_seed);

// Loads and validates a scenario; relative rig paths are resolved against `root`.
Scenario LoadScenario(const std::string& path, const std::string& root = ".");

}  // namespace mfvins::sim
