// An example external detector plugin: OpenCV's aruco detector behind MonoTag's C ABI.
// Build it as a shared library and pass its path: `monotag detect IMG --detector libX.so`.
// Config (JSON): {"dictionary": <OpenCV predefined dictionary number>, "name": "DICT_..."}.
#include <opencv2/aruco.hpp>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "monotag/plugins/detector_plugin_abi.h"

namespace {

struct ExampleDetector {
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::DetectorParameters> params;
};

void* Create(const char* config_json, char* error, size_t error_size) {
  try {
    const nlohmann::json config = nlohmann::json::parse(config_json);
    for (const auto& item : config.items()) {
      if (item.key() != "dictionary") {
        std::snprintf(error, error_size, "unknown key '%s'", item.key().c_str());
        return nullptr;
      }
    }
    auto* detector = new ExampleDetector;
    detector->dictionary = cv::aruco::getPredefinedDictionary(config.value("dictionary", 0));  // DICT_4X4_50
    detector->params = cv::aruco::DetectorParameters::create();
    detector->params->perspectiveRemovePixelPerCell = 8;
    detector->params->perspectiveRemoveIgnoredMarginPerCell = 0.25;
    return detector;
  } catch (const std::exception& e) {
    std::snprintf(error, error_size, "%s", e.what());
    return nullptr;
  }
}

int32_t Detect(void* handle, const uint8_t* gray, int32_t width, int32_t height, int32_t stride,
               monotag_detection* out, int32_t capacity) {
  auto* detector = static_cast<ExampleDetector*>(handle);
  const cv::Mat image(height, width, CV_8UC1, const_cast<uint8_t*>(gray), static_cast<size_t>(stride));
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(image, detector->dictionary, corners, ids, detector->params);
  for (size_t i = 0; i < ids.size() && static_cast<int32_t>(i) < capacity; ++i) {
    out[i].id = ids[i];
    out[i].decision_margin = -1.0;
    for (int k = 0; k < 4; ++k) {  // OpenCV's order and pixel convention are already canonical
      out[i].corners_px[2 * k] = corners[i][k].x;
      out[i].corners_px[2 * k + 1] = corners[i][k].y;
    }
  }
  return static_cast<int32_t>(ids.size());
}

void Destroy(void* handle) { delete static_cast<ExampleDetector*>(handle); }

const monotag_detector_plugin kPlugin = {MONOTAG_DETECTOR_PLUGIN_ABI_VERSION, "example_aruco", "DICT_4X4_50",
                                         Create, Detect, Destroy};

}  // namespace

extern "C" __attribute__((visibility("default"))) const monotag_detector_plugin* monotag_detector_plugin_entry(void) {
  return &kPlugin;
}
