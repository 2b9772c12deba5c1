#include "mfvins/io/euroc_dataset.h"

#include <yaml-cpp/yaml.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "mfvins/io/config_error.h"

namespace mfvins {
namespace fs = std::filesystem;
namespace {

std::string Line(int n) { return "line " + std::to_string(n); }

// Splits one csv row; returns false for comment and empty lines.
bool SplitRow(const std::string& raw, std::vector<std::string>* cells) {
  std::string line = raw;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.empty() || line[0] == '#') return false;
  cells->clear();
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    const size_t a = cell.find_first_not_of(" \t"), b = cell.find_last_not_of(" \t");
    cells->push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
  }
  return true;
}

int64_t ParseStamp(const std::string& s, const std::string& file, int line) {
  size_t used = 0;
  int64_t v = 0;
  try {
    v = std::stoll(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || s.empty())
    throw ConfigError(file, "", Line(line) + ": bad timestamp '" + s + "'");
  return v;
}

double ParseNumber(const std::string& s, const std::string& file, int line) {
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || s.empty())
    throw ConfigError(file, "", Line(line) + ": bad number '" + s + "'");
  return v;
}

template <typename F>
void ForEachRow(const std::string& file, size_t columns, F&& f) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file, "", "cannot open file");
  std::string raw;
  std::vector<std::string> cells;
  int n = 0;
  while (std::getline(in, raw)) {
    ++n;
    if (!SplitRow(raw, &cells)) continue;
    if (cells.size() < columns) {
      throw ConfigError(file, "",
                        Line(n) + ": expected " + std::to_string(columns) + " columns, got " +
                            std::to_string(cells.size()));
    }
    f(cells, n);
  }
}

// What is wrong with a PNG file's chunk structure, or "" when it is whole: every chunk's
// length fits the file, its CRC matches, and IEND closes it (PNG specification, section 5).
// Checked before decoding so that a broken image is named in one line of ours: a decoder
// would print the library's own message ("libpng error: Read Error") and nothing else.
std::string PngDefect(const std::string& bytes) {
  static const char kSignature[] = "\x89PNG\r\n\x1a\n";
  if (bytes.size() < 8 || bytes.compare(0, 8, kSignature, 8) != 0) return "not a PNG file";
  auto u32 = [&](size_t at) {
    const auto* b = reinterpret_cast<const unsigned char*>(bytes.data() + at);
    return (uint32_t(b[0]) << 24) | (uint32_t(b[1]) << 16) | (uint32_t(b[2]) << 8) | b[3];
  };
  size_t at = 8;
  while (at + 12 <= bytes.size()) {
    const uint32_t length = u32(at);
    if (length > bytes.size() - at - 12)
      return "truncated PNG (" + std::to_string(bytes.size()) + " bytes, a chunk at byte " +
             std::to_string(at) + " runs past the end)";
    const auto* type = reinterpret_cast<const Bytef*>(bytes.data() + at + 4);
    const uLong crc = crc32(crc32(0L, Z_NULL, 0), type, 4 + length);
    if (crc != u32(at + 8 + length))
      return "corrupt PNG (CRC mismatch in the chunk at byte " + std::to_string(at) + ")";
    if (bytes.compare(at + 4, 4, "IEND") == 0) return "";
    at += 12 + length;
  }
  return "truncated PNG (" + std::to_string(bytes.size()) + " bytes, no IEND chunk)";
}

// An image file decoded, or a ConfigError naming it and what is wrong, in one line.
cv::Mat ReadImageFile(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw ConfigError(path, "", "image listed in data.csv is missing");
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) throw ConfigError(path, "", "image cannot be read");
  if (bytes.empty()) throw ConfigError(path, "", "image file is empty");
  if (bytes.compare(0, 4, "\x89PNG") == 0) {
    const std::string defect = PngDefect(bytes);
    if (!defect.empty()) throw ConfigError(path, "", defect);
  }
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
  cv::Mat img = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  if (img.empty()) throw ConfigError(path, "", "not a readable image");
  return img;
}

constexpr size_t kMaxWarnings = 20;

void Warn(EurocDataset* ds, const std::string& what) {
  if (ds->warnings.size() < kMaxWarnings) ds->warnings.push_back(what);
}

ImageList ReadImageList(const fs::path& folder, EurocDataset* ds) {
  ImageList list;
  list.folder = folder.string();
  const std::string csv = (folder / "data.csv").string();
  ForEachRow(csv, 2, [&](const std::vector<std::string>& c, int line) {
    const int64_t t = ParseStamp(c[0], csv, line);
    if (!list.frames.empty() && t <= list.frames.back().first) {
      ++ds->dropped_frames_out_of_order;
      Warn(ds, csv + ": " + Line(line) + ": timestamp does not follow the previous frame, dropped");
      return;
    }
    list.frames.emplace_back(t, c[1]);
  });
  return list;
}

YAML::Node LoadYaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  if (text.rfind("%YAML:", 0) == 0) text = text.substr(std::min(text.size(), text.find('\n') + 1));
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, "",
                      "not valid YAML (line " + std::to_string(e.mark.line + 1) + "): " + e.msg);
  }
}

// EuRoC's own camera sensor.yaml: T_BS (camera in body), intrinsics, distortion, resolution.
CameraCalibration ReadEurocCameraYaml(const std::string& path, const std::string& label) {
  const YAML::Node y = LoadYaml(path);
  CameraCalibration c;
  c.label = label;
  try {
    for (const char* key : {"T_BS", "intrinsics", "resolution", "distortion_coefficients"}) {
      if (!y[key]) throw ConfigError(path, key, "missing");
    }
    const auto data = y["T_BS"]["data"].as<std::vector<double>>();
    if (data.size() != 16) throw ConfigError(path, "T_BS", "expected 16 numbers in data");
    Mat4 T;
    for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = data[i];
    c.T_c_b =
        SE3(NormalizeRotation(T.topLeftCorner<3, 3>()), Vec3(T.topRightCorner<3, 1>())).Inverse();
    c.camera_model = y["camera_model"] ? y["camera_model"].as<std::string>() : "pinhole";
    c.intrinsics = y["intrinsics"].as<std::vector<double>>();
    const auto res = y["resolution"].as<std::vector<int>>();
    if (res.size() != 2) throw ConfigError(path, "resolution", "expected 2 numbers");
    c.width = res[0];
    c.height = res[1];
    const std::string model =
        y["distortion_model"] ? y["distortion_model"].as<std::string>() : "radtan";
    c.distortion_model = model == "radial-tangential" ? "radtan" : model;
    c.distortion_coeffs = y["distortion_coefficients"].as<std::vector<double>>();
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, "", "malformed camera sensor.yaml: " + e.msg);
  }
  MakeCameraModel(c, path);  // validates
  return c;
}

bool ReadEurocImuYaml(const std::string& path, ImuCalibration* imu) {
  if (!fs::exists(path)) return false;
  const YAML::Node y = LoadYaml(path);
  const char* keys[] = {"gyroscope_noise_density", "gyroscope_random_walk",
                        "accelerometer_noise_density", "accelerometer_random_walk", "rate_hz"};
  for (const char* k : keys)
    if (!y[k]) return false;
  imu->gyroscope_noise_density = y["gyroscope_noise_density"].as<double>();
  imu->gyroscope_random_walk = y["gyroscope_random_walk"].as<double>();
  imu->accelerometer_noise_density = y["accelerometer_noise_density"].as<double>();
  imu->accelerometer_random_walk = y["accelerometer_random_walk"].as<double>();
  imu->update_rate = y["rate_hz"].as<double>();
  return true;
}

}  // namespace

EurocDataset LoadEurocDataset(const std::string& dir_in) {
  fs::path dir(dir_in);
  if (!fs::exists(dir)) throw ConfigError(dir_in, "", "no such folder");
  if (dir.filename() == "mav0" || (!fs::exists(dir / "mav0") && fs::exists(dir / "imu0")))
    dir = dir.parent_path();
  const fs::path mav0 = dir / "mav0";
  if (!fs::is_directory(mav0))
    throw ConfigError(dir.string(), "", "no mav0/ folder: not an EuRoC/ASL dataset");

  EurocDataset ds;
  ds.root = dir.string();
  for (int i = 0; fs::exists(mav0 / ("cam" + std::to_string(i))); ++i) {
    ds.cameras.push_back(ReadImageList(mav0 / ("cam" + std::to_string(i)), &ds));
  }
  if (ds.cameras.empty()) throw ConfigError(mav0.string(), "", "no cam0/ folder");
  for (const ImageList& cam : ds.cameras)
    if (cam.frames.empty())
      throw ConfigError((fs::path(cam.folder) / "data.csv").string(), "",
                        "lists no images (an interrupted export?)");
  for (size_t i = 0; i < ds.cameras.size(); ++i) {
    const fs::path d = mav0 / ("depth" + std::to_string(i));
    if (!fs::exists(d)) break;
    ds.depth.push_back(ReadImageList(d, &ds));
  }
  if (!ds.depth.empty() && ds.depth.size() != ds.cameras.size()) ds.depth.clear();

  // Calibration: Kalibr files beside mav0/ first.
  const fs::path camchain = dir / "camchain-imucam.yaml";
  if (fs::exists(camchain)) {
    ds.rig = LoadCamchain(camchain.string());
    if (ds.rig.cameras.size() < ds.cameras.size()) {
      throw ConfigError(
          camchain.string(), "cam" + std::to_string(ds.rig.cameras.size()),
          "missing: the dataset has " + std::to_string(ds.cameras.size()) + " cameras");
    }
    ds.rig.cameras.resize(ds.cameras.size());
  } else {
    for (size_t i = 0; i < ds.cameras.size(); ++i) {
      ds.rig.cameras.push_back(ReadEurocCameraYaml(
          (fs::path(ds.cameras[i].folder) / "sensor.yaml").string(), "cam" + std::to_string(i)));
    }
  }
  const fs::path imu_yaml = dir / "imu.yaml";
  if (fs::exists(imu_yaml)) {
    ds.imu_calibration = LoadImuCalibration(imu_yaml.string());
    ds.has_imu_calibration = true;
  } else {
    ds.has_imu_calibration =
        ReadEurocImuYaml((mav0 / "imu0" / "sensor.yaml").string(), &ds.imu_calibration);
  }

  const std::string imu_csv = (mav0 / "imu0" / "data.csv").string();
  ForEachRow(imu_csv, 7, [&](const std::vector<std::string>& c, int line) {
    ImuSample s;
    s.t_ns = ParseStamp(c[0], imu_csv, line);
    for (int k = 0; k < 3; ++k) {
      s.gyro[k] = ParseNumber(c[1 + k], imu_csv, line);
      s.accel[k] = ParseNumber(c[4 + k], imu_csv, line);
    }
    if (!s.gyro.allFinite() || !s.accel.allFinite()) {
      ++ds.dropped_imu_non_finite;
      Warn(&ds, imu_csv + ": " + Line(line) + ": non-finite value, sample dropped");
      return;
    }
    if (!ds.imu.empty() && s.t_ns <= ds.imu.back().t_ns) {
      ++ds.dropped_imu_out_of_order;
      Warn(&ds, imu_csv + ": " + Line(line) + ": timestamp " + std::to_string(s.t_ns) +
                    " does not follow the previous sample, dropped");
      return;
    }
    ds.imu.push_back(s);
  });

  const fs::path gt_csv = mav0 / "state_groundtruth_estimate0" / "data.csv";
  if (fs::exists(gt_csv)) {
    const std::string f = gt_csv.string();
    ForEachRow(f, 8, [&](const std::vector<std::string>& c, int line) {
      GroundTruthState g;
      g.t_ns = ParseStamp(c[0], f, line);
      double v[16] = {};
      for (size_t k = 1; k < std::min<size_t>(c.size(), 17); ++k)
        v[k - 1] = ParseNumber(c[k], f, line);
      // EuRoC order: p (3), q (w, x, y, z), v (3), gyro bias (3), accel bias (3).
      g.T_w_b = SE3(Quat(v[3], v[4], v[5], v[6]), Vec3(v[0], v[1], v[2]));
      g.v_w = Vec3(v[7], v[8], v[9]);
      g.gyro_bias = Vec3(v[10], v[11], v[12]);
      g.accel_bias = Vec3(v[13], v[14], v[15]);
      ds.ground_truth.push_back(g);
    });
  }
  return ds;
}

cv::Mat EurocDataset::LoadImage(size_t cam, size_t index) const {
  const ImageList& list = cameras.at(cam);
  const std::string path = (fs::path(list.folder) / "data" / list.frames.at(index).second).string();
  cv::Mat img = ReadImageFile(path);
  if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
  if (img.depth() == CV_16U) img.convertTo(img, CV_8U, 1.0 / 256.0);
  return img;
}

cv::Mat EurocDataset::LoadDepth(size_t cam, size_t index) const {
  if (depth.empty()) return cv::Mat();
  const ImageList& list = depth.at(cam);
  const std::string path = (fs::path(list.folder) / "data" / list.frames.at(index).second).string();
  const cv::Mat mm = ReadImageFile(path);
  if (mm.depth() != CV_16U) throw ConfigError(path, "", "not a 16-bit depth image");
  cv::Mat m;
  mm.convertTo(m, CV_32F, 1e-3);
  return m;
}

EurocStream::EurocStream(EurocDataset dataset, bool with_depth)
    : dataset_(std::move(dataset)), with_depth_(with_depth && !dataset_.depth.empty()) {
  for (const ImageList& l : dataset_.cameras)
    for (const auto& f : l.frames) stamps_.push_back(f.first);
  std::sort(stamps_.begin(), stamps_.end());
  stamps_.erase(std::unique(stamps_.begin(), stamps_.end()), stamps_.end());
}

std::optional<SensorEvent> EurocStream::Next() {
  const bool imu_left = imu_index_ < dataset_.imu.size();
  const bool frame_left = stamp_index_ < stamps_.size();
  if (!imu_left && !frame_left) return std::nullopt;
  SensorEvent e;
  if (imu_left && (!frame_left || dataset_.imu[imu_index_].t_ns <= stamps_[stamp_index_])) {
    e.type = SensorEvent::Type::kImu;
    e.imu = dataset_.imu[imu_index_++];
    return e;
  }
  e.type = SensorEvent::Type::kFrame;
  const int64_t t = stamps_[stamp_index_++];
  e.frame.t_ns = t;
  for (size_t c = 0; c < dataset_.cameras.size(); ++c) {
    const auto& frames = dataset_.cameras[c].frames;
    const auto it =
        std::lower_bound(frames.begin(), frames.end(), std::make_pair(t, std::string()));
    const bool has = it != frames.end() && it->first == t;
    const size_t idx = static_cast<size_t>(it - frames.begin());
    cv::Mat image, depth;
    if (has) {
      try {
        image = dataset_.LoadImage(c, idx);
        if (with_depth_) depth = dataset_.LoadDepth(c, idx);
      } catch (const ConfigError& err) {
        warnings_.push_back(err.what());
        image = cv::Mat();
        depth = cv::Mat();
      }
    }
    e.frame.images.push_back(image);
    if (with_depth_) e.frame.depth.push_back(depth);
  }
  return e;
}

}  // namespace mfvins
