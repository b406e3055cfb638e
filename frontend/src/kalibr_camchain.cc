#include "monotag/frontend/kalibr_camchain.h"

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <regex>
#include <sstream>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/logging.h"

namespace monotag {
namespace {

std::vector<double> Numbers(const YAML::Node& camera, const std::string& where, const char* field, size_t count) {
  const YAML::Node node = camera[field];
  if (!node) throw ConfigError(where + ": field '" + field + "' is missing");
  if (!node.IsSequence() || node.size() != count)
    throw ConfigError(where + ": field '" + field + "' must be a list of " + std::to_string(count) + " numbers");
  std::vector<double> values;
  for (const YAML::Node& item : node) {
    try {
      values.push_back(item.as<double>());
    } catch (const YAML::Exception&) {
      throw ConfigError(where + ": field '" + field + "' must hold numbers");
    }
  }
  return values;
}

std::string Text(const YAML::Node& camera, const std::string& where, const char* field, const std::string& fallback) {
  const YAML::Node node = camera[field];
  if (!node) return fallback;
  if (!node.IsScalar()) throw ConfigError(where + ": field '" + field + "' must be a name");
  return node.as<std::string>();
}

}  // namespace

bool LooksLikeKalibrCamchain(const std::string& text) {
  static const std::regex top_level_camera(R"((^|\n)cam[0-9]+\s*:)");
  return std::regex_search(text, top_level_camera);
}

Camera ReadKalibrCamchain(const std::string& path, const std::string& text) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& error) {
    throw ConfigError("calibration '" + path + "' is not valid YAML: " + error.what());
  }
  if (!root.IsMap() || !root["cam0"])
    throw ConfigError("calibration '" + path + "': a Kalibr camchain needs a camera 'cam0'");
  std::vector<std::string> others;
  for (const auto& entry : root) {
    const std::string key = entry.first.as<std::string>();
    if (key != "cam0" && key.rfind("cam", 0) == 0) others.push_back(key);
  }
  if (!others.empty()) {
    std::string names;
    for (const std::string& n : others) names += (names.empty() ? "" : ", ") + n;
    Log()->warn("calibration '{}': using cam0 of the Kalibr camchain; {} not used", path, names);
  }
  const YAML::Node camera = root["cam0"];
  const std::string where = "calibration '" + path + "' cam0";
  if (!camera.IsMap()) throw ConfigError(where + ": expected a map of fields");
  const std::string camera_model = Text(camera, where, "camera_model", "pinhole");
  if (camera_model != "pinhole")
    throw ConfigError(where + ": camera_model '" + camera_model +
                      "' is not supported (pinhole with distortion radtan, equidistant or none)");
  const std::string distortion_model = Text(camera, where, "distortion_model", "none");
  const std::vector<double> intrinsics = Numbers(camera, where, "intrinsics", 4);
  const std::vector<double> resolution = Numbers(camera, where, "resolution", 2);
  if (resolution[0] != std::floor(resolution[0]) || resolution[1] != std::floor(resolution[1]))
    throw ConfigError(where + ": field 'resolution' must hold whole numbers");
  std::vector<double> params = intrinsics;
  CameraModelType model = CameraModelType::kPinhole;
  if (distortion_model == "radtan") {
    model = CameraModelType::kRadTan;
    const std::vector<double> d = Numbers(camera, where, "distortion_coeffs", 4);
    params.insert(params.end(), {d[0], d[1], d[2], d[3], 0.0});
  } else if (distortion_model == "equidistant") {
    model = CameraModelType::kFisheye;
    const std::vector<double> d = Numbers(camera, where, "distortion_coeffs", 4);
    params.insert(params.end(), d.begin(), d.end());
  } else if (distortion_model != "none") {
    throw ConfigError(where + ": distortion_model '" + distortion_model +
                      "' is not supported (radtan, equidistant or none)");
  }
  const int width = static_cast<int>(resolution[0]), height = static_cast<int>(resolution[1]);
  if (intrinsics[2] < 0 || intrinsics[2] > width || intrinsics[3] < 0 || intrinsics[3] > height)
    throw ConfigError(where + ": principal point (" + std::to_string(intrinsics[2]) + ", " +
                      std::to_string(intrinsics[3]) + ") lies outside the " + std::to_string(width) + "x" +
                      std::to_string(height) + " image");
  try {
    return Camera(model, width, height, params);
  } catch (const ConfigError& error) {
    throw ConfigError(where + ": " + error.what());
  }
}

void WriteKalibrCamchain(const std::string& path, const Camera& camera) {
  const std::vector<double> d = camera.distortion();
  std::string distortion_model = "none";
  std::vector<double> coeffs;
  if (camera.model() == CameraModelType::kRadTan) {
    if (d.size() > 4 && d[4] != 0.0)
      throw ConfigError("Kalibr's radtan model has no k3 (this camera's is " + std::to_string(d[4]) +
                        "): calibrate with k3 fixed at 0 to write a Kalibr camchain");
    distortion_model = "radtan";
    coeffs.assign(d.begin(), d.begin() + 4);
  } else if (camera.model() == CameraModelType::kFisheye) {
    distortion_model = "equidistant";
    coeffs = d;
  }
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap << YAML::Key << "cam0" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "camera_model" << YAML::Value << "pinhole";
  out << YAML::Key << "distortion_model" << YAML::Value << distortion_model;
  out << YAML::Key << "distortion_coeffs" << YAML::Value << YAML::Flow << coeffs;
  out << YAML::Key << "intrinsics" << YAML::Value << YAML::Flow
      << std::vector<double>{camera.fx(), camera.fy(), camera.cx(), camera.cy()};
  out << YAML::Key << "resolution" << YAML::Value << YAML::Flow << std::vector<int>{camera.width(), camera.height()};
  out << YAML::EndMap << YAML::EndMap;
  WriteFileAtomically(path, std::string(out.c_str()) + "\n");
}

}  // namespace monotag
