#pragma once
// Calibration boards and their detection in one image. A ChArUco board (squares with
// ArUco markers in the white ones) gives corners with ids, so partial views count; a
// chessboard must be seen whole. Board frame: corners on z = 0, in metres.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "monotag/core/image.h"

namespace monotag::calib {

struct BoardSpec {
  std::string type = "charuco";  // charuco | chessboard
  int squares_x = 5;             // squares along x (columns)
  int squares_y = 7;             // squares along y (rows)
  double square_m = 0.04;
  double marker_m = 0.02;                  // charuco only
  std::string dictionary = "DICT_6X6_250";  // charuco only

  // Throws ConfigError naming the field.
  void Validate() const;
  // Inner corners: (squares_x - 1) * (squares_y - 1).
  int NumCorners() const { return (squares_x - 1) * (squares_y - 1); }
};

// "5x7" -> squares_x 5, squares_y 7; throws ConfigError otherwise.
void ParseSquares(const std::string& text, BoardSpec* spec);

struct BoardView {
  std::vector<Eigen::Vector2d> pixels;     // detected corners, subpixel
  std::vector<Eigen::Vector3d> points_m;   // the same corners on the board (z = 0)
  std::vector<int> ids;                    // corner ids (row-major inner corners)
};

// The corners of `spec` found in `gray`; empty when the board is not found (a chessboard
// not seen whole, a ChArUco board with fewer than 6 corners).
BoardView DetectBoard(const Image& gray, const BoardSpec& spec);

}  // namespace monotag::calib
