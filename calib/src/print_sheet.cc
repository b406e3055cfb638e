#include "monotag/calib/print_sheet.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/aruco/charuco.hpp>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/frontend/marker_dictionary.h"

namespace monotag::calib {
namespace {

constexpr double kPointsPerMm = 72.0 / 25.4;
constexpr double kLabelMm = 3.0;     // text height
constexpr double kLabelGapMm = 7.0;  // below a marker, for its label

struct PageSize {
  double width_mm, height_mm;
};

PageSize PageOf(const std::string& page) {
  if (page == "a4") return {210.0, 297.0};
  if (page == "letter") return {215.9, 279.4};
  throw ConfigError("print: page '" + page + "' is not a4 or letter");
}

// A cairo surface writing into memory, so that the file is written atomically at the end.
class Sheet {
 public:
  Sheet(const std::string& path, const PageSize& page) : path_(path), page_(page) {
    const std::string ext = std::filesystem::path(path).extension().string();
    const double w = page.width_mm * kPointsPerMm, h = page.height_mm * kPointsPerMm;
    if (ext == ".pdf") {
      surface_ = cairo_pdf_surface_create_for_stream(&Sheet::Append, this, w, h);
    } else if (ext == ".svg") {
      svg_ = true;
      surface_ = cairo_svg_surface_create_for_stream(&Sheet::Append, this, w, h);
      cairo_svg_surface_restrict_to_version(surface_, CAIRO_SVG_VERSION_1_2);
    } else {
      throw ConfigError("print: output '" + path + "' must end in .pdf or .svg");
    }
    cr_ = cairo_create(surface_);
    cairo_scale(cr_, kPointsPerMm, kPointsPerMm);  // draw in millimetres
    cairo_select_font_face(cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_, kLabelMm);
  }
  ~Sheet() {
    if (cr_) cairo_destroy(cr_);
    if (surface_) cairo_surface_destroy(surface_);
  }
  cairo_t* cr() { return cr_; }
  bool svg() const { return svg_; }

  void Text(double x_mm, double y_mm, const std::string& text) {
    cairo_set_source_rgb(cr_, 0, 0, 0);
    cairo_move_to(cr_, x_mm, y_mm);
    cairo_show_text(cr_, text.c_str());
  }

  // The page's header (print at 100 %) and its 10 mm check bar.
  void Furniture(const SheetOptions& options, const std::string& title) {
    Text(options.margin_mm, options.margin_mm - 6.0, title + " - print at 100 % (no fit to page); the bar below is 10 mm");
    const double y = page_.height_mm - options.margin_mm + 4.0;
    cairo_rectangle(cr_, options.margin_mm, y, 10.0, 2.0);
    cairo_fill(cr_);
    Text(options.margin_mm + 12.0, y + 2.0, "10 mm check bar");
  }

  void NextPage() {
    if (svg_) throw ConfigError("print: '" + path_ + "' needs more than one page: an SVG holds one (write a .pdf)");
    cairo_show_page(cr_);
  }

  void Finish() {
    cairo_destroy(cr_);
    cr_ = nullptr;
    cairo_surface_finish(surface_);
    const cairo_status_t status = cairo_surface_status(surface_);
    cairo_surface_destroy(surface_);
    surface_ = nullptr;
    if (status != CAIRO_STATUS_SUCCESS)
      throw RunError(std::string("print: cairo failed: ") + cairo_status_to_string(status));
    WriteFileAtomically(path_, bytes_);
  }

 private:
  static cairo_status_t Append(void* closure, const unsigned char* data, unsigned int length) {
    static_cast<Sheet*>(closure)->bytes_.append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
  }

  std::string path_;
  PageSize page_;
  bool svg_ = false;
  cairo_surface_t* surface_ = nullptr;
  cairo_t* cr_ = nullptr;
  std::string bytes_;
};

// The marker's black cells as one path filled once (adjacent cells leave no seams).
void DrawMarker(cairo_t* cr, const MarkerPattern& pattern, double x_mm, double y_mm, double side_mm) {
  const double cell = side_mm / pattern.cells;
  cairo_set_source_rgb(cr, 0, 0, 0);
  for (int r = 0; r < pattern.cells; ++r)
    for (int c = 0; c < pattern.cells; ++c)
      if (!pattern.IsWhite(c, r)) cairo_rectangle(cr, x_mm + c * cell, y_mm + r * cell, cell, cell);
  cairo_fill(cr);
}

std::string Millimetres(double mm) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f mm", mm);
  return text;
}

}  // namespace

void PrintMarkers(const std::string& path, const std::string& dictionary, const std::vector<PrintedMarker>& markers,
                  const SheetOptions& options) {
  if (markers.empty()) throw ConfigError("print: no markers to print");
  const PageSize page = PageOf(options.page);
  const double area_w = page.width_mm - 2 * options.margin_mm, area_h = page.height_mm - 2 * options.margin_mm;
  for (const PrintedMarker& m : markers) {
    if (!(m.side_mm > 0.0)) throw ConfigError("print: marker " + std::to_string(m.id) + " needs a positive side");
    if (m.side_mm > area_w - 4.0 || m.side_mm + kLabelGapMm > area_h - 4.0)
      throw ConfigError("print: a " + Millimetres(m.side_mm) + " marker does not fit the printable " +
                        Millimetres(area_w) + " x " + Millimetres(area_h) + " of a " + options.page + " page");
  }
  Sheet sheet(path, page);
  sheet.Furniture(options, "MonoTag markers " + dictionary);
  // Row by row; the white gap between markers is at least two cells (each keeps a quiet
  // zone of one cell) and 8 mm.
  double x = options.margin_mm, y = options.margin_mm, row_height = 0.0;
  for (const PrintedMarker& m : markers) {
    const MarkerPattern pattern = MakeMarkerPattern(dictionary, m.id);
    const double gap = std::max(8.0, 2.0 * m.side_mm / pattern.cells);
    if (x > options.margin_mm && x + m.side_mm > page.width_mm - options.margin_mm) {
      x = options.margin_mm;
      y += row_height;
      row_height = 0.0;
    }
    if (y + m.side_mm + kLabelGapMm > page.height_mm - options.margin_mm) {
      sheet.NextPage();
      sheet.Furniture(options, "MonoTag markers " + dictionary);
      x = options.margin_mm;
      y = options.margin_mm;
      row_height = 0.0;
    }
    DrawMarker(sheet.cr(), pattern, x, y, m.side_mm);
    const std::string label = (m.label.empty() ? "" : m.label + "  ") + dictionary + " id " + std::to_string(m.id) +
                              ", side " + Millimetres(m.side_mm);
    sheet.Text(x, y + m.side_mm + 5.0, label);
    cairo_text_extents_t extents;
    cairo_text_extents(sheet.cr(), label.c_str(), &extents);
    x += std::max(m.side_mm, extents.x_advance) + gap;
    row_height = std::max(row_height, m.side_mm + kLabelGapMm + gap);
  }
  sheet.Finish();
}

void PrintBoard(const std::string& path, const BoardSpec& board, const SheetOptions& options) {
  board.Validate();
  const PageSize page = PageOf(options.page);
  const double square = 1000.0 * board.square_m;
  const double width = board.squares_x * square, height = board.squares_y * square;
  if (width > page.width_mm - 2 * options.margin_mm || height + kLabelGapMm > page.height_mm - 2 * options.margin_mm)
    throw ConfigError("print: a " + Millimetres(width) + " x " + Millimetres(height) + " board does not fit a " +
                      options.page + " page with " + Millimetres(options.margin_mm) + " margins");
  Sheet sheet(path, page);
  sheet.Furniture(options, "MonoTag " + board.type + " board");
  const double x0 = (page.width_mm - width) / 2, y0 = options.margin_mm + 2.0;
  cairo_t* cr = sheet.cr();
  cairo_set_source_rgb(cr, 0, 0, 0);
  std::string label = std::to_string(board.squares_x) + "x" + std::to_string(board.squares_y) + " squares of " +
                      Millimetres(square);
  if (board.type == "chessboard") {
    for (int r = 0; r < board.squares_y; ++r)
      for (int c = 0; c < board.squares_x; ++c)
        if ((r + c) % 2 == 0) cairo_rectangle(cr, x0 + c * square, y0 + r * square, square, square);
    cairo_fill(cr);
  } else {
    // OpenCV's own board: its markers' corners (board frame, x right, y down the page) say
    // which squares hold a marker; the others are black.
    const auto dictionary = cv::aruco::getPredefinedDictionary(*OpenCvDictionaryId(board.dictionary));
    const cv::Ptr<cv::aruco::CharucoBoard> charuco = cv::aruco::CharucoBoard::create(
        board.squares_x, board.squares_y, static_cast<float>(square), static_cast<float>(1000.0 * board.marker_m),
        dictionary);
    std::vector<std::vector<bool>> holds(board.squares_y, std::vector<bool>(board.squares_x, false));
    for (size_t i = 0; i < charuco->ids.size(); ++i) {
      const std::vector<cv::Point3f>& corners = charuco->objPoints[i];
      const double left = std::min({corners[0].x, corners[1].x, corners[2].x, corners[3].x});
      const double top = std::min({corners[0].y, corners[1].y, corners[2].y, corners[3].y});
      const int c = static_cast<int>(left / square), r = static_cast<int>(top / square);
      if (r >= 0 && r < board.squares_y && c >= 0 && c < board.squares_x) holds[r][c] = true;
      DrawMarker(cr, MakeMarkerPattern(board.dictionary, charuco->ids[i]), x0 + left, y0 + top, 1000.0 * board.marker_m);
    }
    for (int r = 0; r < board.squares_y; ++r)
      for (int c = 0; c < board.squares_x; ++c)
        if (!holds[r][c]) cairo_rectangle(cr, x0 + c * square, y0 + r * square, square, square);
    cairo_fill(cr);
    label += ", " + board.dictionary + " markers of " + Millimetres(1000.0 * board.marker_m);
  }
  sheet.Text(x0, y0 + height + 5.0, label);
  sheet.Finish();
}

}  // namespace monotag::calib
