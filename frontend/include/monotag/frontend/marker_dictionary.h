#pragma once
// Marker dictionaries by OpenCV name (DICT_4X4_50, DICT_ARUCO_ORIGINAL, DICT_APRILTAG_36h11,
// ...) and their bit patterns, without exposing OpenCV.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace monotag {

// OpenCV's cv::aruco::PREDEFINED_DICTIONARY_NAME value, or nullopt for an unknown name.
std::optional<int> OpenCvDictionaryId(const std::string& name);
int MarkerDictionarySize(const std::string& name);  // number of ids; throws ConfigError

// The printed pattern including its one-cell black border: `cells` x `cells`, row-major
// from the top-left as printed, 1 = white.
struct MarkerPattern {
  int cells = 0;
  std::vector<uint8_t> white;
  bool IsWhite(int col, int row) const { return white[row * cells + col] != 0; }
};

// Throws ConfigError for an unknown dictionary or an id outside it.
MarkerPattern MakeMarkerPattern(const std::string& dictionary, int id);

}  // namespace monotag
