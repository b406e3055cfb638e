#include "monotag/frontend/marker_dictionary.h"

#include <opencv2/aruco.hpp>
#include <utility>

#include "monotag/core/errors.h"

namespace monotag {
namespace {

const std::vector<std::pair<std::string, int>>& DictionaryTable() {
  static const std::vector<std::pair<std::string, int>> table = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
      {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
      {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
      {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
      {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
      {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11},
  };
  return table;
}

cv::Ptr<cv::aruco::Dictionary> DictionaryOrThrow(const std::string& name) {
  const auto id = OpenCvDictionaryId(name);
  if (!id) {
    std::string known;
    for (const auto& entry : DictionaryTable()) known += (known.empty() ? "" : ", ") + entry.first;
    throw ConfigError("unknown marker dictionary '" + name + "' (known: " + known + ")");
  }
  return cv::aruco::getPredefinedDictionary(*id);
}

}  // namespace

std::optional<int> OpenCvDictionaryId(const std::string& name) {
  for (const auto& entry : DictionaryTable()) {
    if (entry.first == name) return entry.second;
  }
  return std::nullopt;
}

int MarkerDictionarySize(const std::string& name) {
  return DictionaryOrThrow(name)->bytesList.rows;
}

MarkerPattern MakeMarkerPattern(const std::string& dictionary, int id) {
  const cv::Ptr<cv::aruco::Dictionary> dict = DictionaryOrThrow(dictionary);
  if (id < 0 || id >= dict->bytesList.rows)
    throw ConfigError("marker id " + std::to_string(id) + " is not in " + dictionary + " (0.." +
                      std::to_string(dict->bytesList.rows - 1) + ")");
  MarkerPattern pattern;
  pattern.cells = dict->markerSize + 2;
  cv::Mat image;
  cv::aruco::drawMarker(dict, id, pattern.cells, image, 1);  // one pixel per cell
  pattern.white.resize(pattern.cells * pattern.cells);
  for (int row = 0; row < pattern.cells; ++row)
    for (int col = 0; col < pattern.cells; ++col)
      pattern.white[row * pattern.cells + col] = image.at<uint8_t>(row, col) > 127 ? 1 : 0;
  return pattern;
}

}  // namespace monotag
