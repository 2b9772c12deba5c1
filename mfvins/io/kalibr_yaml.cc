#include "mfvins/io/kalibr_yaml.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "mfvins/camera/kannala_brandt.h"
#include "mfvins/camera/pinhole_radtan.h"
#include "mfvins/io/config_error.h"

namespace mfvins {
namespace {

const std::vector<std::string> kCameraKeys = {
    "camera_model", "intrinsics",        "distortion_model", "distortion_coeffs", "resolution",
    "T_cam_imu",    "timeshift_cam_imu", "rostopic",         "cam_overlaps",      "T_cn_cnm1"};
const std::vector<std::string> kImuKeys = {"accelerometer_noise_density",
                                           "accelerometer_random_walk", "gyroscope_noise_density",
                                           "gyroscope_random_walk", "update_rate"};

// Reads a file into a YAML node. OpenCV-style "%YAML:1.0" headers (as TUM VI ships them)
// are not YAML directives, so that first line is dropped before parsing.
YAML::Node LoadYamlFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  if (text.rfind("%YAML:", 0) == 0) {
    const size_t eol = text.find('\n');
    text = eol == std::string::npos ? std::string() : text.substr(eol + 1);
  }
  try {
    YAML::Node node = YAML::Load(text);
    if (!node.IsMap()) throw ConfigError(path, "", "expected a mapping at the top level");
    return node;
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, "",
                      "not valid YAML (line " + std::to_string(e.mark.line + 1) + "): " + e.msg);
  }
}

// Rejects keys that look like a misspelling of a known one; other unknown keys are kept
// silent because Kalibr and other tools add their own.
void CheckKeys(const YAML::Node& node, const std::vector<std::string>& known,
               const std::string& file, const std::string& prefix) {
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    for (const std::string& k : known) {
      if (EditDistance(key, k) <= 2 && !node[k]) {
        throw ConfigError(file, prefix + key, "unknown key, did you mean '" + k + "'?");
      }
    }
  }
}

YAML::Node Require(const YAML::Node& node, const std::string& key, const std::string& file,
                   const std::string& prefix) {
  const YAML::Node child = node[key];
  if (!child) throw ConfigError(file, prefix + key, "missing");
  return child;
}

template <typename T>
T As(const YAML::Node& node, const std::string& file, const std::string& key,
     const std::string& expected) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(file, key, "expected " + expected);
  }
}

std::vector<double> Numbers(const YAML::Node& node, size_t count, const std::string& file,
                            const std::string& key) {
  const std::string expected = std::to_string(count) + " numbers";
  if (!node.IsSequence()) throw ConfigError(file, key, "expected a list of " + expected);
  if (node.size() != count) {
    throw ConfigError(file, key, "expected " + expected + ", got " + std::to_string(node.size()));
  }
  std::vector<double> out;
  for (const auto& v : node) {
    const double x = As<double>(v, file, key, expected);
    if (!std::isfinite(x)) throw ConfigError(file, key, "non-finite value");
    out.push_back(x);
  }
  return out;
}

SE3 ReadTransform(const YAML::Node& node, const std::string& file, const std::string& key) {
  if (!node.IsSequence() || node.size() != 4) {
    throw ConfigError(file, key, "expected a 4x4 matrix (4 rows of 4 numbers)");
  }
  Mat4 T;
  for (int r = 0; r < 4; ++r) {
    if (!node[r].IsSequence() || node[r].size() != 4) {
      throw ConfigError(file, key,
                        "expected a 4x4 matrix, row " + std::to_string(r) + " has " +
                            std::to_string(node[r].size()) + " entries");
    }
    const std::vector<double> row = Numbers(node[r], 4, file, key);
    for (int c = 0; c < 4; ++c) T(r, c) = row[c];
  }
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    throw ConfigError(file, key, "last row must be [0, 0, 0, 1]");
  }
  const Mat3 R = T.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Mat3::Identity()).norm() > 1e-5 || R.determinant() < 0.0) {
    throw ConfigError(file, key, "rotation block is not a rotation matrix");
  }
  return SE3(NormalizeRotation(R), Vec3(T.topRightCorner<3, 1>()));
}

void EmitDoubles(YAML::Emitter& out, const std::vector<double>& v) {
  out << YAML::Flow << YAML::BeginSeq;
  for (double x : v) out << x;
  out << YAML::EndSeq;
}

void WriteFile(const std::string& path, const YAML::Emitter& out) {
  std::ofstream f(path);
  if (!f) throw ConfigError(path, "", "cannot write file");
  f << out.c_str() << "\n";
  if (!f) throw ConfigError(path, "", "write failed");
}

}  // namespace

CameraRig TrueRigOf(const std::string& dataset, const CameraRig& handed) {
  std::string root = dataset;
  while (root.size() > 1 && root.back() == '/') root.pop_back();
  const std::string leaf = root.substr(root.find_last_of('/') + 1);
  if (leaf == "mav0") root = root.size() > 4 ? root.substr(0, root.size() - 5) : ".";
  const std::string path = root + "/truth/camchain-imucam.yaml";
  if (!std::ifstream(path)) return handed;
  return LoadCamchain(path);
}

CameraRig LoadCamchain(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  CameraRig rig;
  for (int i = 0;; ++i) {
    const std::string label = "cam" + std::to_string(i);
    const YAML::Node cam = root[label];
    if (!cam) break;
    const std::string p = label + "/";
    if (!cam.IsMap()) throw ConfigError(path, label, "expected a mapping");
    CheckKeys(cam, kCameraKeys, path, p);

    CameraCalibration c;
    c.label = label;
    c.camera_model = As<std::string>(Require(cam, "camera_model", path, p), path,
                                     p + "camera_model", "a string");
    const std::vector<double> intr =
        Numbers(Require(cam, "intrinsics", path, p), 4, path, p + "intrinsics");
    c.intrinsics = intr;
    c.distortion_model = As<std::string>(Require(cam, "distortion_model", path, p), path,
                                         p + "distortion_model", "a string");
    c.distortion_coeffs =
        Numbers(Require(cam, "distortion_coeffs", path, p), 4, path, p + "distortion_coeffs");
    const std::vector<double> res =
        Numbers(Require(cam, "resolution", path, p), 2, path, p + "resolution");
    c.width = static_cast<int>(res[0]);
    c.height = static_cast<int>(res[1]);
    if (c.width <= 0 || c.height <= 0 || c.width != res[0] || c.height != res[1]) {
      throw ConfigError(path, p + "resolution", "expected two positive integers");
    }
    c.T_c_b = ReadTransform(Require(cam, "T_cam_imu", path, p), path, p + "T_cam_imu");
    if (cam["timeshift_cam_imu"]) {
      c.timeshift_cam_imu =
          As<double>(cam["timeshift_cam_imu"], path, p + "timeshift_cam_imu", "a number");
    }
    if (cam["rostopic"])
      c.rostopic = As<std::string>(cam["rostopic"], path, p + "rostopic", "a string");
    if (cam["cam_overlaps"]) {
      c.cam_overlaps = As<std::vector<int>>(cam["cam_overlaps"], path, p + "cam_overlaps",
                                            "a list of camera indices");
    }
    MakeCameraModel(c, path);  // validates model names and intrinsics
    rig.cameras.push_back(std::move(c));
  }
  if (rig.cameras.empty()) throw ConfigError(path, "cam0", "missing (no camera in the file)");
  return rig;
}

void SaveCamchain(const CameraRig& rig, const std::string& path) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const CameraCalibration& c = rig.cameras[i];
    out << YAML::Key << "cam" + std::to_string(i) << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "T_cam_imu" << YAML::Value << YAML::BeginSeq;
    const Mat4 T = c.T_c_b.Matrix();
    for (int r = 0; r < 4; ++r) EmitDoubles(out, {T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
    out << YAML::EndSeq;
    if (!c.cam_overlaps.empty()) {
      out << YAML::Key << "cam_overlaps" << YAML::Value << YAML::Flow << c.cam_overlaps;
    }
    out << YAML::Key << "camera_model" << YAML::Value << c.camera_model;
    out << YAML::Key << "distortion_coeffs" << YAML::Value;
    EmitDoubles(out, c.distortion_coeffs);
    out << YAML::Key << "distortion_model" << YAML::Value << c.distortion_model;
    out << YAML::Key << "intrinsics" << YAML::Value;
    EmitDoubles(out, c.intrinsics);
    out << YAML::Key << "resolution" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.width
        << c.height << YAML::EndSeq;
    if (!c.rostopic.empty()) out << YAML::Key << "rostopic" << YAML::Value << c.rostopic;
    out << YAML::Key << "timeshift_cam_imu" << YAML::Value << c.timeshift_cam_imu;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  WriteFile(path, out);
}

ImuCalibration LoadImuCalibration(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  const bool nested = root["imu0"].IsDefined() && root["imu0"].IsMap();
  const YAML::Node node = nested ? root["imu0"] : root;
  const std::string p = nested ? "imu0/" : "";
  CheckKeys(node, kImuKeys, path, p);
  ImuCalibration imu;
  double* fields[] = {&imu.accelerometer_noise_density, &imu.accelerometer_random_walk,
                      &imu.gyroscope_noise_density, &imu.gyroscope_random_walk, &imu.update_rate};
  for (size_t i = 0; i < kImuKeys.size(); ++i) {
    const double v =
        As<double>(Require(node, kImuKeys[i], path, p), path, p + kImuKeys[i], "a number");
    if (!std::isfinite(v) || v <= 0.0) {
      throw ConfigError(path, p + kImuKeys[i], "must be a positive number");
    }
    *fields[i] = v;
  }
  if (node["rostopic"])
    imu.rostopic = As<std::string>(node["rostopic"], path, p + "rostopic", "a string");
  return imu;
}

void SaveImuCalibration(const ImuCalibration& imu, const std::string& path) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "accelerometer_noise_density" << YAML::Value
      << imu.accelerometer_noise_density;
  out << YAML::Key << "accelerometer_random_walk" << YAML::Value << imu.accelerometer_random_walk;
  out << YAML::Key << "gyroscope_noise_density" << YAML::Value << imu.gyroscope_noise_density;
  out << YAML::Key << "gyroscope_random_walk" << YAML::Value << imu.gyroscope_random_walk;
  out << YAML::Key << "update_rate" << YAML::Value << imu.update_rate;
  if (!imu.rostopic.empty()) out << YAML::Key << "rostopic" << YAML::Value << imu.rostopic;
  out << YAML::EndMap;
  WriteFile(path, out);
}

std::unique_ptr<CameraModel> MakeCameraModel(const CameraCalibration& c, const std::string& where) {
  const std::string p = c.label.empty() ? "" : c.label + "/";
  if (c.camera_model != "pinhole") {
    throw ConfigError(where, p + "camera_model",
                      "unsupported model '" + c.camera_model + "' (supported: pinhole)");
  }
  if (c.intrinsics.size() != 4) throw ConfigError(where, p + "intrinsics", "expected 4 numbers");
  if (c.distortion_coeffs.size() != 4) {
    throw ConfigError(where, p + "distortion_coeffs", "expected 4 numbers");
  }
  if (!(c.intrinsics[0] > 0.0 && c.intrinsics[1] > 0.0)) {
    throw ConfigError(where, p + "intrinsics", "focal lengths must be positive");
  }
  if (c.distortion_model == "equidistant") {
    Kb4Intrinsics k;
    k.fx = c.intrinsics[0];
    k.fy = c.intrinsics[1];
    k.cx = c.intrinsics[2];
    k.cy = c.intrinsics[3];
    for (int i = 0; i < 4; ++i) k.k[i] = c.distortion_coeffs[i];
    return std::make_unique<KannalaBrandt4>(c.width, c.height, k);
  }
  if (c.distortion_model == "radtan") {
    PinholeRadtanIntrinsics k;
    k.fx = c.intrinsics[0];
    k.fy = c.intrinsics[1];
    k.cx = c.intrinsics[2];
    k.cy = c.intrinsics[3];
    for (int i = 0; i < 4; ++i) k.d[i] = c.distortion_coeffs[i];
    return std::make_unique<PinholeRadtan>(c.width, c.height, k);
  }
  throw ConfigError(
      where, p + "distortion_model",
      "unsupported model '" + c.distortion_model + "' (supported: equidistant, radtan)");
}

}  // namespace mfvins
