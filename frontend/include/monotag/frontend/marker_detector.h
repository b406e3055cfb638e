#pragma once
// The marker detector interface every plugin implements. Detections come out canonical:
// corners in ArUco order (top-left, top-right, bottom-right, bottom-left as seen on the
// printed marker) and OpenCV's pixel convention (centre of pixel (0,0) at 0.0). Each
// plugin converts its library's conventions; tests/plugins holds every plugin to this.

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "monotag/core/image.h"

namespace monotag {

struct MarkerDetection {
  int id = -1;
  std::array<Eigen::Vector2d, 4> corners_px;
  // Detector-specific quality when the library reports one (AprilTag decision margin,
  // Hamming distance); negative when unknown.
  double decision_margin = -1.0;
  int hamming = -1;
};

class MarkerDetector {
 public:
  virtual ~MarkerDetector() = default;
  // `gray` must be an 8-bit single-channel image. Results are sorted by id, then by the
  // x of the first corner, so that output order never depends on library internals.
  virtual std::vector<MarkerDetection> Detect(const Image& gray) = 0;
  virtual std::string name() const = 0;
  // The dictionary in OpenCV's naming (DICT_APRILTAG_36h11, ...).
  virtual std::string dictionary() const = 0;
  // The effective configuration, defaults included: written to effective_config.json
  // and hashed by the observation cache.
  virtual nlohmann::json config() const = 0;
};

// Sorts detections into the documented deterministic order.
void SortDetections(std::vector<MarkerDetection>* detections);

}  // namespace monotag
