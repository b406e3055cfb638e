#pragma once
// Printable fixtures at exact physical size: markers, calibration boards and constellation
// faces as PDF (any number of A4 or Letter pages) or SVG (one page), drawn as vectors with
// cairo. Every page says to print at 100 % and carries a 10 mm check bar; every marker has
// its dictionary, id and side printed beside it. Sides are the black squares' (what
// markers.json's side_m measures).

#include <string>
#include <vector>

#include "monotag/calib/calibration_board.h"

namespace monotag::calib {

struct PrintedMarker {
  int id = 0;
  double side_mm = 0.0;
  std::string label;  // printed under the marker (its dictionary, id and side are added)
};

struct SheetOptions {
  std::string page = "a4";  // a4 | letter
  double margin_mm = 15.0;
};

// The format follows the extension (.pdf or .svg). Throws ConfigError for an unknown page
// or extension, a marker larger than the printable area, or an SVG that needs more than
// one page; the file is written atomically.
void PrintMarkers(const std::string& path, const std::string& dictionary, const std::vector<PrintedMarker>& markers,
                  const SheetOptions& options = {});

// A ChArUco board (markers where OpenCV's board puts them, the other squares black) or a
// chessboard (the top-left square black), `board` in metres as for detection.
void PrintBoard(const std::string& path, const BoardSpec& board, const SheetOptions& options = {});

}  // namespace monotag::calib
