#include "monotag/calib/calibration_board.h"

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "monotag/core/errors.h"
#include "monotag/frontend/marker_dictionary.h"

namespace monotag::calib {
namespace {

// ChArUco views with fewer corners constrain a camera too little to be worth keeping.
constexpr int kMinCharucoCorners = 6;

cv::Mat Gray(const Image& image) {
  if (image.channels != 1) throw ConfigError("calibration images must be grey (one channel)");
  return cv::Mat(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.pixels.data()));
}

}  // namespace

void BoardSpec::Validate() const {
  if (type != "charuco" && type != "chessboard")
    throw ConfigError("board: type '" + type + "' is not charuco or chessboard");
  if (squares_x < 3 || squares_y < 3 || squares_x > 100 || squares_y > 100)
    throw ConfigError("board: squares must be between 3x3 and 100x100, got " + std::to_string(squares_x) + "x" +
                      std::to_string(squares_y));
  if (!(square_m > 0.0) || square_m > 1.0)
    throw ConfigError("board: square side must be in (0, 1] m, got " + std::to_string(square_m));
  if (type == "charuco") {
    if (!(marker_m > 0.0) || marker_m >= square_m)
      throw ConfigError("board: marker side must be in (0, square side), got " + std::to_string(marker_m) +
                        " m with squares of " + std::to_string(square_m) + " m");
    if (!OpenCvDictionaryId(dictionary)) throw ConfigError("board: unknown dictionary '" + dictionary + "'");
  }
}

void ParseSquares(const std::string& text, BoardSpec* spec) {
  int x = 0, y = 0;
  char separator = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &x, &separator, &y, &extra) != 3 || separator != 'x')
    throw ConfigError("board: squares '" + text + "' must look like 5x7");
  spec->squares_x = x;
  spec->squares_y = y;
}

BoardView DetectBoard(const Image& image, const BoardSpec& spec) {
  const cv::Mat gray = Gray(image);
  BoardView view;
  if (spec.type == "chessboard") {
    const cv::Size pattern(spec.squares_x - 1, spec.squares_y - 1);
    std::vector<cv::Point2f> corners;
    if (!cv::findChessboardCorners(gray, pattern, corners,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
      return view;
    cv::cornerSubPix(gray, corners, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-3));
    for (size_t i = 0; i < corners.size(); ++i) {
      const int id = static_cast<int>(i);
      view.ids.push_back(id);
      view.pixels.emplace_back(corners[i].x, corners[i].y);
      view.points_m.emplace_back((id % pattern.width + 1) * spec.square_m, (id / pattern.width + 1) * spec.square_m, 0.0);
    }
    return view;
  }
  const cv::Ptr<cv::aruco::Dictionary> dictionary = cv::aruco::getPredefinedDictionary(*OpenCvDictionaryId(spec.dictionary));
  const cv::Ptr<cv::aruco::CharucoBoard> board = cv::aruco::CharucoBoard::create(
      spec.squares_x, spec.squares_y, static_cast<float>(spec.square_m), static_cast<float>(spec.marker_m), dictionary);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(gray, dictionary, marker_corners, marker_ids);
  if (marker_ids.empty()) return view;
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, board, corners, ids);
  if (static_cast<int>(ids.size()) < kMinCharucoCorners) return view;
  for (size_t i = 0; i < ids.size(); ++i) {
    const cv::Point3f& p = board->chessboardCorners[ids[i]];
    view.ids.push_back(ids[i]);
    view.pixels.emplace_back(corners[i].x, corners[i].y);
    view.points_m.emplace_back(p.x, p.y, p.z);
  }
  return view;
}

}  // namespace monotag::calib
