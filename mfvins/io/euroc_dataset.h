#pragma once
// EuRoC/ASL dataset folders, as written by the simulator, by EuRoC itself or by anyone:
//   DIR/mav0/cam{i}/data.csv (#timestamp [ns],filename) and data/<t_ns>.png
//   DIR/mav0/imu0/data.csv   (#timestamp [ns],w_RS_S_x..z [rad s^-1],a_RS_S_x..z [m s^-2])
//   DIR/mav0/state_groundtruth_estimate0/data.csv (t, p, q w-first, v, b_w, b_a)
//   DIR/mav0/depth{i}/data.csv + data/<t_ns>.png (16-bit, mm of range along the ray)
// Calibration: Kalibr camchain-imucam.yaml and imu.yaml beside mav0/ when present, else
// the EuRoC sensor.yaml files (T_BS, intrinsics, distortion) inside each sensor folder.
// Problems are ConfigErrors naming the file and line.

#include <string>
#include <vector>

#include "mfvins/io/sensor_stream.h"

namespace mfvins {

struct ImageList {
  std::string folder;                                   // .../mav0/cam0
  std::vector<std::pair<int64_t, std::string>> frames;  // stamp, file name
};

struct EurocDataset {
  std::string root;  // the folder that holds mav0/
  CameraRig rig;
  ImuCalibration imu_calibration;
  bool has_imu_calibration = false;
  std::vector<ImageList> cameras;
  std::vector<ImageList> depth;  // empty, or one per camera
  std::vector<ImuSample> imu;
  std::vector<GroundTruthState> ground_truth;
  // What the reader dropped instead of passing on: IMU rows whose stamp does not follow the
  // previous one (duplicates, out of order), rows with NaN or infinite values, image rows
  // out of order. `warnings` holds a one-line description of the first few.
  int dropped_imu_out_of_order = 0;
  int dropped_imu_non_finite = 0;
  int dropped_frames_out_of_order = 0;
  std::vector<std::string> warnings;

  // Grayscale image of camera `cam`, frame `index` (16-bit images are scaled to 8 bits).
  cv::Mat LoadImage(size_t cam, size_t index) const;
  // Range image in metres (CV_32F), or an empty Mat when the dataset has no depth.
  cv::Mat LoadDepth(size_t cam, size_t index) const;
};

// DIR may be the folder holding mav0/ or mav0/ itself.
EurocDataset LoadEurocDataset(const std::string& dir);

// Reads a dataset as a time-ordered stream (frames grouped by stamp across cameras).
class EurocStream : public SensorStream {
 public:
  explicit EurocStream(EurocDataset dataset, bool with_depth = false);
  std::optional<SensorEvent> Next() override;
  const CameraRig& rig() const override { return dataset_.rig; }
  const ImuCalibration& imu_calibration() const override { return dataset_.imu_calibration; }
  const EurocDataset& dataset() const { return dataset_; }
  // One line per image that data.csv lists but that cannot be read; such a camera's image
  // is left empty in its frame and the stream goes on.
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  std::vector<std::string> warnings_;
  EurocDataset dataset_;
  bool with_depth_;
  size_t imu_index_ = 0;
  std::vector<int64_t> stamps_;  // union of camera stamps
  size_t stamp_index_ = 0;
};

}  // namespace mfvins
