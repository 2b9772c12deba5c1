#include "sim/scenario.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>

#include "mfvins/geometry/so3.h"
#include "mfvins/io/config_error.h"

namespace mfvins::sim {
namespace {

void CheckKnown(const YAML::Node& node, const std::vector<std::string>& known,
                const std::string& file, const std::string& prefix) {
  if (!node.IsMap())
    throw ConfigError(file, prefix.empty() ? "(top)" : prefix, "expected a mapping");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string hint;
    for (const auto& k : known)
      if (EditDistance(key, k) <= 2) hint = ", did you mean '" + k + "'?";
    throw ConfigError(file, prefix + key, "unknown key" + hint);
  }
}

template <typename T>
void Get(const YAML::Node& node, const std::string& key, T* out, const std::string& file,
         const std::string& prefix) {
  if (!node[key]) return;
  try {
    *out = node[key].as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(file, prefix + key, "wrong type");
  }
}

void ReadSensor(const YAML::Node& node, const std::string& path, SensorSettings* sensor) {
  CheckKnown(node,
             {"noise_std_dn", "vignetting", "exposure", "lens_unmodelled_px", "exposure_ms",
              "exposure_samples"},
             path, "sensor/");
  Get(node, "exposure_ms", &sensor->exposure_ms, path, "sensor/");
  if (!std::isfinite(sensor->exposure_ms) || sensor->exposure_ms < 0.0 ||
      sensor->exposure_ms > 40.0)
    throw ConfigError(path, "sensor/exposure_ms", "expected 0 to 40 ms");
  Get(node, "exposure_samples", &sensor->exposure_samples, path, "sensor/");
  if (sensor->exposure_samples < 0 || sensor->exposure_samples > 63 ||
      (sensor->exposure_samples > 0 && sensor->exposure_samples % 2 == 0))
    throw ConfigError(path, "sensor/exposure_samples",
                      "expected 0 (automatic) or an odd count up to 63");
  Get(node, "lens_unmodelled_px", &sensor->lens_unmodelled_px, path, "sensor/");
  Get(node, "noise_std_dn", &sensor->noise_std_dn, path, "sensor/");
  Get(node, "vignetting", &sensor->vignetting, path, "sensor/");
  Get(node, "exposure", &sensor->exposure, path, "sensor/");
}

// A number or a list of numbers.
std::vector<double> NumberOrList(const YAML::Node& node, const std::string& key,
                                 const std::string& file) {
  try {
    if (node.IsSequence()) return node.as<std::vector<double>>();
    return {node.as<double>()};
  } catch (const YAML::Exception&) {
    throw ConfigError(file, key, "expected a number or a list of numbers");
  }
}

void ReadCalibrationError(const YAML::Node& node, const std::string& path, CalibrationError* e) {
  const std::string prefix = "calibration_error/";
  CheckKnown(node, {"timeshift_ms", "rotation_deg", "translation_mm", "seed"}, path, prefix);
  if (node["timeshift_ms"]) {
    if (!node["timeshift_ms"].IsSequence())
      throw ConfigError(path, prefix + "timeshift_ms", "expected a list, one value per camera");
    e->timeshift_ms = NumberOrList(node["timeshift_ms"], prefix + "timeshift_ms", path);
  }
  if (node["rotation_deg"])
    e->rotation_deg = NumberOrList(node["rotation_deg"], prefix + "rotation_deg", path);
  if (node["translation_mm"])
    e->translation_mm = NumberOrList(node["translation_mm"], prefix + "translation_mm", path);
  Get(node, "seed", &e->seed, path, prefix);
  for (const auto* v : {&e->timeshift_ms, &e->rotation_deg, &e->translation_mm})
    for (double x : *v)
      if (!std::isfinite(x)) throw ConfigError(path, prefix, "values must be finite");
}

std::string Resolve(const std::string& root, const std::string& p) {
  return std::filesystem::path(p).is_absolute() ? p : (std::filesystem::path(root) / p).string();
}

}  // namespace

Scenario LoadScenario(const std::string& path, const std::string& root) {
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path, "", "cannot open file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, "",
                      "not valid YAML (line " + std::to_string(e.mark.line + 1) + "): " + e.msg);
  }
  CheckKnown(doc,
             {"name", "description", "world", "trajectory", "duration", "rig", "sensor", "extends",
              "occluder", "faults", "calibration_error"},
             path, "");
  Scenario sc;
  if (doc["extends"]) {
    // A variant: everything from the base, then this file's few overrides.
    for (const char* key : {"world", "trajectory", "rig", "occluder"}) {
      if (doc[key]) throw ConfigError(path, key, "not allowed in a file that extends another");
    }
    std::string base;
    Get(doc, "extends", &base, path, "");
    const auto base_path = std::filesystem::path(path).parent_path() / base;
    if (!std::filesystem::exists(base_path)) {
      throw ConfigError(path, "extends", "no such file " + base_path.string());
    }
    sc = LoadScenario(base_path.string(), root);
  }
  sc.file = path;
  if (!doc["name"]) throw ConfigError(path, "name", "missing");
  Get(doc, "name", &sc.name, path, "");
  Get(doc, "description", &sc.description, path, "");
  Get(doc, "duration", &sc.duration, path, "");
  if (sc.duration < 0) throw ConfigError(path, "duration", "must be >= 0");
  if (doc["faults"]) sc.faults = ParseFaults(doc["faults"], path);
  if (doc["calibration_error"])
    ReadCalibrationError(doc["calibration_error"], path, &sc.calibration_error);
  if (doc["extends"]) {
    if (doc["sensor"]) ReadSensor(doc["sensor"], path, &sc.sensor);
    return sc;
  }
  if (doc["occluder"]) {
    CheckKnown(doc["occluder"], {"distance", "lateral"}, path, "occluder/");
    sc.occluder.enabled = true;
    Get(doc["occluder"], "distance", &sc.occluder.distance, path, "occluder/");
    Get(doc["occluder"], "lateral", &sc.occluder.lateral, path, "occluder/");
    if (!(sc.occluder.distance > 0.3)) {
      throw ConfigError(path, "occluder/distance", "must be more than 0.3 m");
    }
  }

  if (doc["world"]) {
    const YAML::Node w = doc["world"];
    CheckKnown(
        w,
        {"seed", "length", "width", "height", "pedestrians", "moving_vehicle", "bay_occupancy",
         "plain_wall_fraction", "pillar_spacing", "lamp_spacing", "surface_detail"},
        path, "world/");
    GarageOptions& g = sc.world;
    Get(w, "seed", &g.seed, path, "world/");
    Get(w, "length", &g.length, path, "world/");
    Get(w, "width", &g.width, path, "world/");
    Get(w, "height", &g.height, path, "world/");
    Get(w, "pedestrians", &g.pedestrians, path, "world/");
    Get(w, "moving_vehicle", &g.moving_vehicle, path, "world/");
    Get(w, "bay_occupancy", &g.bay_occupancy, path, "world/");
    Get(w, "plain_wall_fraction", &g.plain_wall_fraction, path, "world/");
    Get(w, "pillar_spacing", &g.pillar_spacing, path, "world/");
    Get(w, "lamp_spacing", &g.lamp_spacing, path, "world/");
    Get(w, "surface_detail", &g.surface_detail, path, "world/");
    if (g.length < 20 || g.width < 20)
      throw ConfigError(path, "world/length", "garage must be at least 20 x 20 m");
  }

  if (!doc["trajectory"]) throw ConfigError(path, "trajectory", "missing");
  const YAML::Node tr = doc["trajectory"];
  CheckKnown(tr,
             {"waypoints", "stops", "speed", "lateral_accel", "body_height", "seed",
              "control_spacing", "length", "turn_rate", "ramp_distance", "vibration_deg"},
             path, "trajectory/");
  TrajectoryOptions& t = sc.trajectory;
  if (!tr["waypoints"] || !tr["waypoints"].IsSequence() || tr["waypoints"].size() < 2) {
    throw ConfigError(path, "trajectory/waypoints",
                      "expected a list of at least two [x, y] points");
  }
  for (const auto& p : tr["waypoints"]) {
    if (!p.IsSequence() || p.size() != 2) {
      throw ConfigError(path, "trajectory/waypoints", "every waypoint must be [x, y]");
    }
    try {
      t.waypoints.emplace_back(p[0].as<double>(), p[1].as<double>());
    } catch (const YAML::Exception&) {
      throw ConfigError(path, "trajectory/waypoints", "waypoint coordinates must be numbers");
    }
    const auto& q = t.waypoints.back();
    if (q.x() < 0.5 || q.y() < 0.5 || q.x() > sc.world.length - 0.5 ||
        q.y() > sc.world.width - 0.5) {
      throw ConfigError(path, "trajectory/waypoints", "waypoint outside the garage");
    }
  }
  Get(tr, "speed", &t.speed, path, "trajectory/");
  Get(tr, "lateral_accel", &t.lateral_accel, path, "trajectory/");
  Get(tr, "body_height", &t.body_height, path, "trajectory/");
  Get(tr, "seed", &t.seed, path, "trajectory/");
  Get(tr, "control_spacing", &t.control_spacing, path, "trajectory/");
  Get(tr, "stops", &t.stops, path, "trajectory/");
  Get(tr, "length", &t.length, path, "trajectory/");
  Get(tr, "turn_rate", &t.turn_rate, path, "trajectory/");
  Get(tr, "ramp_distance", &t.ramp_distance, path, "trajectory/");
  Get(tr, "vibration_deg", &t.vibration_deg, path, "trajectory/");
  for (int i : t.stops) {
    if (i <= 0 || i >= static_cast<int>(t.waypoints.size()) - 1) {
      throw ConfigError(path, "trajectory/stops", "stop indices must name inner waypoints");
    }
  }
  if (t.length < 0) throw ConfigError(path, "trajectory/length", "must be >= 0");
  if (!(t.speed > 0)) throw ConfigError(path, "trajectory/speed", "must be positive");

  if (doc["rig"]) {
    CheckKnown(doc["rig"], {"camchain", "imu"}, path, "rig/");
    Get(doc["rig"], "camchain", &sc.camchain, path, "rig/");
    Get(doc["rig"], "imu", &sc.imu, path, "rig/");
  }
  sc.camchain = Resolve(root, sc.camchain);
  sc.imu = Resolve(root, sc.imu);
  if (doc["sensor"]) ReadSensor(doc["sensor"], path, &sc.sensor);
  return sc;
}

uint64_t NoiseSeedFor(uint64_t base, uint64_t noise_seed) {
  if (noise_seed == 0) return base;
  auto splitmix = [](uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  };
  return splitmix(base ^ splitmix(noise_seed));
}

void ApplyNoiseSeed(Scenario* sc, uint64_t noise_seed) {
  // Only once, from the scenario as loaded: a second call would mix the seeds twice.
  if (sc->noise_seed != 0) throw std::logic_error("ApplyNoiseSeed: the noise seed is already set");
  sc->noise_seed = noise_seed;
  if (noise_seed == 0) return;
  sc->trajectory.seed = NoiseSeedFor(sc->trajectory.seed, noise_seed);
  sc->world.noise_seed = NoiseSeedFor(sc->world.seed, noise_seed);
  std::mt19937_64 rng(NoiseSeedFor(0x6A17ull, noise_seed));
  sc->occluder.gait_phase = std::uniform_real_distribution<double>(0.0, 2 * M_PI)(rng);
}

CameraRig HandedCalibration(const CameraRig& truth, const CalibrationError& error) {
  const size_t n = truth.cameras.size();
  auto value = [n](const std::vector<double>& v, size_t i, const char* what) {
    if (v.size() != 1 && v.size() != n)
      throw std::invalid_argument(std::string("calibration_error/") + what + ": " +
                                  std::to_string(v.size()) + " values for " + std::to_string(n) +
                                  " cameras (give one, or one per camera)");
    return v.size() == 1 ? v[0] : v[i];
  };
  if (!error.timeshift_ms.empty() && error.timeshift_ms.size() != n)
    throw std::invalid_argument(
        "calibration_error/timeshift_ms: " + std::to_string(error.timeshift_ms.size()) +
        " values for " + std::to_string(n) + " cameras");
  std::mt19937_64 rng(NoiseSeedFor(0xCA11Bull, error.seed));
  std::normal_distribution<double> normal(0.0, 1.0);
  auto draw = [&](const std::vector<double>& v, size_t i, const char* what) -> Vec3 {
    if (v.empty()) return Vec3::Zero();
    const Vec3 g(normal(rng), normal(rng), normal(rng));
    const double x = value(v, i, what);
    // One value: a sigma per axis. One per camera: that size in a random direction.
    return v.size() == 1 && n > 1 ? x * g : x * g.normalized();
  };
  CameraRig handed = truth;
  if (error.empty()) return handed;  // bit for bit the truth
  for (size_t i = 0; i < n; ++i) {
    CameraCalibration& c = handed.cameras[i];
    if (!error.timeshift_ms.empty()) c.timeshift_cam_imu += error.timeshift_ms[i] * 1e-3;
    const Vec3 rot = draw(error.rotation_deg, i, "rotation_deg") * (M_PI / 180.0);
    const Vec3 trans = draw(error.translation_mm, i, "translation_mm") * 1e-3;
    if (error.rotation_deg.empty() && error.translation_mm.empty()) continue;  // T_c_b as given
    // The camera in the body moved by the error, expressed in the body frame.
    const SE3 T_b_c = c.T_b_c();
    const SE3 T_b_c_handed(ExpQuat(rot) * T_b_c.rotation(), T_b_c.translation() + trans);
    c.T_c_b = T_b_c_handed.Inverse();
  }
  return handed;
}

}  // namespace mfvins::sim
