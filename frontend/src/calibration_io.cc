#include "monotag/frontend/calibration_io.h"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/logging.h"
#include "monotag/frontend/kalibr_camchain.h"

#include <spdlog/spdlog.h>

namespace monotag {
namespace {

std::string Where(const std::string& path, const std::string& field) {
  return "calibration '" + path + "': field '" + field + "'";
}

// A 3x3 camera matrix [fx s cx; 0 fy cy; 0 0 1]: the camera models have no skew, and a
// matrix that is not normalised would be read with the wrong focal length.
void CheckCameraMatrix(const std::string& path, const std::vector<double>& k, const std::string& field) {
  if (k.size() != 9) throw ConfigError(Where(path, field) + ": expected a 3x3 matrix");
  if (k[1] != 0.0)
    throw ConfigError(Where(path, field) + ": skew " + std::to_string(k[1]) +
                      " is not supported (the element at row 0, column 1 must be 0)");
  if (k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0)
    throw ConfigError(Where(path, field) + ": expected [fx 0 cx; 0 fy cy; 0 0 1], got the rows [" +
                      std::to_string(k[3]) + " ...] and [" + std::to_string(k[6]) + " " + std::to_string(k[7]) +
                      " " + std::to_string(k[8]) + "]");
}

// A principal point outside the image is a calibration for another image or a typo.
void CheckPrincipalPoint(const std::string& path, int width, int height, double cx, double cy) {
  if (cx < 0.0 || cx > width || cy < 0.0 || cy > height)
    throw ConfigError("calibration '" + path + "': principal point (" + std::to_string(cx) + ", " +
                      std::to_string(cy) + ") lies outside the " + std::to_string(width) + "x" +
                      std::to_string(height) + " image");
  if (std::abs(cx - 0.5 * width) > 0.2 * width || std::abs(cy - 0.5 * height) > 0.2 * height)
    Log()->warn("calibration '{}': principal point ({:.1f}, {:.1f}) is far from the centre of the {}x{} image",
                path, cx, cy, width, height);
}

// Distortion coefficients in OpenCV order -> our parameter vector for `model`.
Camera MakeCamera(const std::string& path, CameraModelType model, int width, int height,
                  double fx, double fy, double cx, double cy, std::vector<double> dist,
                  const std::string& dist_field) {
  CheckPrincipalPoint(path, width, height, cx, cy);
  std::vector<double> params = {fx, fy, cx, cy};
  switch (model) {
    case CameraModelType::kPinhole:
      for (double d : dist) {
        if (d != 0.0)
          throw ConfigError(Where(path, dist_field) +
                            ": non-zero distortion with the pinhole model");
      }
      break;
    case CameraModelType::kRadTan:
      // 4 (k1 k2 p1 p2), 5 (+k3), or 8/12/14 with the rational/prism terms all zero.
      if (dist.size() < 4)
        throw ConfigError(Where(path, dist_field) + ": radtan needs at least 4 coefficients");
      for (size_t i = 5; i < dist.size(); ++i) {
        if (dist[i] != 0.0)
          throw ConfigError(Where(path, dist_field) +
                            ": rational/prism distortion terms are not supported");
      }
      dist.resize(5, 0.0);
      params.insert(params.end(), dist.begin(), dist.end());
      break;
    case CameraModelType::kFisheye:
      if (dist.size() != 4)
        throw ConfigError(Where(path, dist_field) + ": fisheye needs exactly 4 coefficients");
      params.insert(params.end(), dist.begin(), dist.end());
      break;
  }
  try {
    return Camera(model, width, height, params);
  } catch (const ConfigError& error) {
    throw ConfigError("calibration '" + path + "': " + error.what());
  }
}

std::vector<double> ReadNumbers(const cv::FileNode& node, const std::string& path,
                                const std::string& field) {
  if (node.empty()) throw ConfigError(Where(path, field) + " is missing");
  if (node.isMap() && !node["data"].empty()) return ReadNumbers(node["data"], path, field);
  if (node.isSeq()) {
    std::vector<double> values;
    for (const auto& item : node) {
      if (!item.isReal() && !item.isInt())
        throw ConfigError(Where(path, field) + " must hold numbers");
      values.push_back(static_cast<double>(item));
    }
    return values;
  }
  // An !!opencv-matrix.
  cv::Mat matrix;
  node >> matrix;
  if (matrix.empty()) throw ConfigError(Where(path, field) + " is not a matrix or a list");
  matrix.convertTo(matrix, CV_64F);
  return std::vector<double>(matrix.begin<double>(), matrix.end<double>());
}

int ReadInt(const cv::FileNode& node, const std::string& path, const std::string& field) {
  if (node.empty()) throw ConfigError(Where(path, field) + " is missing");
  if (!node.isInt()) throw ConfigError(Where(path, field) + " must be an integer");
  return static_cast<int>(node);
}

CameraModelType ParseModelOrThrow(const std::string& name, const std::string& path,
                                  const std::string& field) {
  const auto model = ParseCameraModel(name);
  if (!model)
    throw ConfigError(Where(path, field) + ": unknown camera model '" + name +
                      "' (pinhole, radtan, fisheye)");
  return *model;
}

Camera ReadEurocSensorYaml(const cv::FileStorage& fs, const std::string& path) {
  const std::vector<double> resolution = ReadNumbers(fs["resolution"], path, "resolution");
  const std::vector<double> intrinsics = ReadNumbers(fs["intrinsics"], path, "intrinsics");
  if (resolution.size() != 2) throw ConfigError(Where(path, "resolution") + ": expected [w, h]");
  if (intrinsics.size() != 4)
    throw ConfigError(Where(path, "intrinsics") + ": expected [fu, fv, cu, cv]");
  std::string distortion_model = "radtan";
  if (!fs["distortion_model"].empty()) distortion_model = static_cast<std::string>(fs["distortion_model"]);
  const CameraModelType model = ParseModelOrThrow(distortion_model, path, "distortion_model");
  return MakeCamera(path, model, static_cast<int>(resolution[0]), static_cast<int>(resolution[1]),
                    intrinsics[0], intrinsics[1], intrinsics[2], intrinsics[3],
                    ReadNumbers(fs["distortion_coefficients"], path, "distortion_coefficients"),
                    "distortion_coefficients");
}

Camera ReadOpenCvYaml(const cv::FileStorage& fs, const std::string& path) {
  const int width = ReadInt(fs["image_width"], path, "image_width");
  const int height = ReadInt(fs["image_height"], path, "image_height");
  const std::vector<double> k = ReadNumbers(fs["camera_matrix"], path, "camera_matrix");
  CheckCameraMatrix(path, k, "camera_matrix");
  std::vector<double> dist;
  if (!fs["distortion_coefficients"].empty())
    dist = ReadNumbers(fs["distortion_coefficients"], path, "distortion_coefficients");
  CameraModelType model = dist.empty() ? CameraModelType::kPinhole : CameraModelType::kRadTan;
  if (!fs["distortion_model"].empty())
    model = ParseModelOrThrow(static_cast<std::string>(fs["distortion_model"]), path,
                              "distortion_model");
  if (model != CameraModelType::kPinhole && fs["distortion_coefficients"].empty())
    throw ConfigError(Where(path, "distortion_coefficients") + " is missing");
  return MakeCamera(path, model, width, height, k[0], k[4], k[2], k[5], dist,
                    "distortion_coefficients");
}

Camera ReadJsonCalibration(const std::string& path) {
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(ReadTextFile(path));
  } catch (const nlohmann::json::exception& error) {
    throw ConfigError("calibration '" + path + "': invalid JSON: " + error.what());
  }
  auto numbers = [&](const char* field) {
    if (!json.contains(field)) throw ConfigError(Where(path, field) + " is missing");
    std::vector<double> values;
    const auto& node = json[field];
    const auto flatten = [&](const nlohmann::json& item, auto&& self) -> void {
      if (item.is_array()) {
        for (const auto& sub : item) self(sub, self);
      } else if (item.is_number()) {
        values.push_back(item.get<double>());
      } else {
        throw ConfigError(Where(path, field) + " must hold numbers");
      }
    };
    flatten(node, flatten);
    return values;
  };
  const std::vector<double> size = numbers("image_size");
  if (size.size() != 2) throw ConfigError(Where(path, "image_size") + ": expected [w, h]");
  const std::vector<double> k = numbers("camera_matrix");
  CheckCameraMatrix(path, k, "camera_matrix");
  std::vector<double> dist;
  if (json.contains("dist_coeffs")) dist = numbers("dist_coeffs");
  std::string model_name = dist.empty() ? "pinhole" : "radtan";
  if (json.contains("model")) {
    if (!json["model"].is_string()) throw ConfigError(Where(path, "model") + " must be a string");
    model_name = json["model"].get<std::string>();
  }
  return MakeCamera(path, ParseModelOrThrow(model_name, path, "model"),
                    static_cast<int>(size[0]), static_cast<int>(size[1]), k[0], k[4], k[2], k[5],
                    dist, "dist_coeffs");
}

}  // namespace

Camera ReadCalibration(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw IoError("calibration file '" + path + "' does not exist");
  if (std::filesystem::path(path).extension() == ".json") return ReadJsonCalibration(path);
  if (const std::string text = ReadTextFile(path); LooksLikeKalibrCamchain(text)) return ReadKalibrCamchain(path, text);

  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw IoError("cannot read calibration '" + path + "'");
  } catch (const cv::Exception& error) {
    throw ConfigError("calibration '" + path + "' is not valid OpenCV YAML: " + error.msg);
  } catch (const std::length_error& error) {  // OpenCV's parser on some damaged files
    throw ConfigError("calibration '" + path + "' is not valid OpenCV YAML (" + error.what() + ")");
  }
  try {
    if (!fs["intrinsics"].empty() && fs["camera_matrix"].empty()) return ReadEurocSensorYaml(fs, path);
    return ReadOpenCvYaml(fs, path);
  } catch (const cv::Exception& error) {
    throw ConfigError("calibration '" + path + "': " + error.msg);
  } catch (const std::length_error& error) {
    throw ConfigError("calibration '" + path + "' is not valid OpenCV YAML (" + error.what() + ")");
  }
}

void WriteCalibrationYaml(const std::string& path, const Camera& camera) {
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << camera.width();
  fs << "image_height" << camera.height();
  fs << "distortion_model" << CameraModelName(camera.model());
  const cv::Matx33d k(camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
  fs << "camera_matrix" << cv::Mat(k);
  std::vector<double> dist = camera.distortion();
  if (dist.empty()) dist.assign(5, 0.0);
  fs << "distortion_coefficients" << cv::Mat(dist).reshape(1, 1);
  WriteFileAtomically(path, fs.releaseAndGetString());
}

}  // namespace monotag
