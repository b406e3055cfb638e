#include "fast_square_detection.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>

#include "monotag/frontend/corner_refinement.h"

namespace monotag {
namespace {

using Quad = std::array<Eigen::Vector2d, 4>;

double Perimeter(const Quad& q) {
  double sum = 0.0;
  for (int k = 0; k < 4; ++k) sum += (q[k] - q[(k + 1) % 4]).norm();
  return sum;
}

// The four vertices moved to the intersections of lines fitted to the outline between
// them: approxPolyDP keeps outline points, which on a small oblique marker can sit
// several pixels from the corner.
void FitSidesToOutline(const std::vector<cv::Point>& contour, std::vector<cv::Point2d>* vertices) {
  const size_t n = contour.size();
  std::array<size_t, 4> at{};
  for (int k = 0; k < 4; ++k) {
    const cv::Point v((*vertices)[k]);
    at[k] = static_cast<size_t>(std::find(contour.begin(), contour.end(), v) - contour.begin());
    if (at[k] == n) return;
  }
  std::array<cv::Vec4d, 4> lines;  // direction, point
  for (int k = 0; k < 4; ++k) {
    const size_t from = at[k], span = (at[(k + 1) % 4] + n - from) % n;
    const size_t trim = std::max<size_t>(1, span / 6);
    if (span < 2 * trim + 2) return;
    // Total least squares: the principal direction of the points' scatter.
    double mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
    const double count = static_cast<double>(span - 2 * trim + 1);
    for (size_t i = trim; i <= span - trim; ++i) {
      mx += contour[(from + i) % n].x;
      my += contour[(from + i) % n].y;
    }
    mx /= count;
    my /= count;
    for (size_t i = trim; i <= span - trim; ++i) {
      const double dx = contour[(from + i) % n].x - mx, dy = contour[(from + i) % n].y - my;
      sxx += dx * dx;
      syy += dy * dy;
      sxy += dx * dy;
    }
    const double angle = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
    lines[k] = cv::Vec4d(std::cos(angle), std::sin(angle), mx, my);
  }
  std::vector<cv::Point2d> fitted(4);
  for (int k = 0; k < 4; ++k) {
    const cv::Vec4d& a = lines[(k + 3) % 4];  // the side ending at vertex k
    const cv::Vec4d& b = lines[k];            // the side starting there
    const double det = a[0] * (-b[1]) - a[1] * (-b[0]);
    if (std::abs(det) < 1e-6) return;
    const double dx = b[2] - a[2], dy = b[3] - a[3];
    const double s = (dx * (-b[1]) - dy * (-b[0])) / det;
    fitted[k] = {a[2] + s * a[0], a[3] + s * a[1]};
    if (cv::norm(fitted[k] - (*vertices)[k]) > 0.25 * n / 4.0 + 2.0) return;  // a bad fit: keep the outline's vertex
  }
  *vertices = fitted;
}

// The outer outline of the component `label` from its first pixel in raster order, by
// Moore-neighbour tracing (8-connected, clockwise on the screen). Empty when the trace runs
// longer than `max_points`.
void TraceOutline(const cv::Mat& labels, int label, cv::Point start, size_t max_points, std::vector<cv::Point>* outline) {
  static const cv::Point kSteps[8] = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}};
  const auto inside = [&](cv::Point p) {
    return p.x >= 0 && p.y >= 0 && p.x < labels.cols && p.y < labels.rows && labels.at<int>(p) == label;
  };
  outline->clear();
  outline->push_back(start);
  // Nothing of the component lies west of or above its first pixel: start looking west.
  int direction = 7;
  cv::Point current = start, second(-1, -1);
  while (outline->size() <= max_points) {
    int found = -1;
    for (int i = 0; i < 8 && found < 0; ++i) {
      const int d = (direction + 5 + i) % 8;
      if (inside(current + kSteps[d])) found = d;
    }
    if (found < 0) return;  // a single pixel
    const cv::Point next = current + kSteps[found];
    if (current == start && next == second) {  // Jacob's criterion: the loop is closed
      outline->pop_back();
      return;
    }
    if (second.x < 0) second = next;
    outline->push_back(next);
    current = next;
    direction = found;
  }
  outline->clear();
}

// Outer outlines of the dark components big enough to be a marker. Labelling the
// components and tracing only marker-sized ones costs half of cv::findContours, which
// traces each of the ~5000 specks of a textured 960x540 threshold image.
void MarkerSizedOutlines(const cv::Mat& dark, double min_perimeter, double max_perimeter, FastSquareWorkspace* ws) {
  const int count = cv::connectedComponentsWithStats(dark, ws->labels, ws->stats, ws->centroids, 8, CV_32S);
  ws->outlines.resize(static_cast<size_t>(count));
  for (int label = 1; label < count; ++label) {
    const int* stat = ws->stats.ptr<int>(label);
    auto& outline = ws->outlines[static_cast<size_t>(label)];
    outline.clear();
    // An 8-connected outline has at most the box's perimeter in points, a diamond half of it.
    const double box_perimeter = 2.0 * (stat[cv::CC_STAT_WIDTH] + stat[cv::CC_STAT_HEIGHT]);
    if (box_perimeter < min_perimeter || box_perimeter > 2.0 * max_perimeter) continue;
    // The first pixel in raster order: the leftmost of the component's top row.
    const int y = stat[cv::CC_STAT_TOP];
    const int* row = ws->labels.ptr<int>(y);
    int x = stat[cv::CC_STAT_LEFT];
    while (row[x] != label) ++x;
    TraceOutline(ws->labels, label, cv::Point(x, y), static_cast<size_t>(max_perimeter), &outline);
  }
}

// Convex four-sided outlines of dark regions, as full-resolution corners clockwise on the
// screen (OpenCV's candidate order).
std::vector<Quad> FindQuads(const cv::Mat& full, const FastSquareOptions& options, FastSquareWorkspace* workspace) {
  cv::Mat small = full;
  if (full.cols > options.segmentation_width) {
    const double s = static_cast<double>(options.segmentation_width) / full.cols;
    cv::resize(full, workspace->reduced,
               cv::Size(options.segmentation_width, std::max(1, static_cast<int>(std::lround(full.rows * s)))), 0, 0,
               cv::INTER_AREA);
    small = workspace->reduced;
  }
  const double sx = static_cast<double>(small.cols) / full.cols, sy = static_cast<double>(small.rows) / full.rows;
  // The window is given in full-resolution pixels: the odd size nearest to it after reduction.
  const int window = std::max(3, 2 * static_cast<int>(std::lround((options.threshold_window * sx - 1.0) / 2.0)) + 1);
  cv::adaptiveThreshold(small, workspace->dark, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV, window,
                        options.threshold_offset);
  const double min_perimeter = options.min_marker_perimeter_rate * std::max(small.cols, small.rows);
  const double max_perimeter = 4.0 * std::max(small.cols, small.rows);
  MarkerSizedOutlines(workspace->dark, min_perimeter, max_perimeter, workspace);
  std::vector<Quad> quads;
  std::vector<cv::Point> polygon;
  for (size_t label = 1; label < workspace->outlines.size(); ++label) {
    const std::vector<cv::Point>& contour = workspace->outlines[label];
    if (contour.empty()) continue;
    const double length = static_cast<double>(contour.size());
    if (length < min_perimeter || length > max_perimeter) continue;
    // An outline much longer than its bounding box (the component's) is no convex quad
    // (texture, blobs): a square's 8-connected outline has at most the box's perimeter in points.
    const int* stat = workspace->stats.ptr<int>(static_cast<int>(label));
    const int spans = stat[cv::CC_STAT_WIDTH] - 1 + stat[cv::CC_STAT_HEIGHT] - 1;
    if (length > 1.2 * 2.0 * spans + 4.0) continue;
    cv::approxPolyDP(contour, polygon, std::max(1.0, 0.03 * length), true);
    if (polygon.size() != 4 || !cv::isContourConvex(polygon)) continue;
    bool ok = true;
    for (int k = 0; k < 4 && ok; ++k) {
      const cv::Point d = polygon[k] - polygon[(k + 1) % 4];
      ok = d.dot(d) >= std::pow(0.05 * length, 2) && polygon[k].x >= 1 && polygon[k].y >= 1 &&
           polygon[k].x < small.cols - 1 && polygon[k].y < small.rows - 1;
    }
    if (!ok) continue;
    std::vector<cv::Point2d> vertices(polygon.begin(), polygon.end());
    FitSidesToOutline(contour, &vertices);
    const cv::Point2d e1 = vertices[1] - vertices[0], e2 = vertices[2] - vertices[0];
    if (e1.x * e2.y - e1.y * e2.x < 0) std::swap(vertices[1], vertices[3]);
    Quad quad;
    for (int k = 0; k < 4; ++k) quad[k] = {(vertices[k].x + 0.5) / sx - 0.5, (vertices[k].y + 0.5) / sy - 0.5};
    // The outline runs through the outermost dark pixels, half a segmentation pixel inside
    // the edge: move the corners out along the diagonals by that much.
    const Eigen::Vector2d centre = 0.25 * (quad[0] + quad[1] + quad[2] + quad[3]);
    const double push = 0.5 * std::sqrt(1.0 / (sx * sx) + 1.0 / (sy * sy));
    for (auto& c : quad) c += push * (c - centre).normalized();
    quads.push_back(quad);
  }
  return quads;
}

double BilinearAt(const cv::Mat& image, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double ax = x - x0, ay = y - y0;
  const uint8_t* r0 = image.ptr<uint8_t>(y0);
  const uint8_t* r1 = image.ptr<uint8_t>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

// Mean gray level of each cell of the (markerSize + 2)^2 grid, sampled through the quad's
// homography at 3x3 points of the cell's inner part (or its centre only). False when a
// sample leaves the image.
bool SampleCells(const cv::Mat& image, const Quad& quad, int cells, bool centre_only, std::vector<double>* values) {
  const cv::Point2f canonical[4] = {{0.f, 0.f}, {float(cells), 0.f}, {float(cells), float(cells)}, {0.f, float(cells)}};
  cv::Point2f corners[4];
  for (int k = 0; k < 4; ++k) corners[k] = cv::Point2f(float(quad[k].x()), float(quad[k].y()));
  const cv::Matx33d h = cv::getPerspectiveTransform(canonical, corners);
  values->assign(static_cast<size_t>(cells * cells), 0.0);
  static const double kOffsets[3] = {0.3, 0.5, 0.7};
  const int first = centre_only ? 1 : 0, last = centre_only ? 1 : 2;
  const double samples = (last - first + 1) * (last - first + 1);
  for (int cy = 0; cy < cells; ++cy) {
    for (int cx = 0; cx < cells; ++cx) {
      double sum = 0.0;
      for (int iy = first; iy <= last; ++iy) {
        for (int ix = first; ix <= last; ++ix) {
          const double ox = kOffsets[ix], oy = kOffsets[iy];
          const cv::Vec3d p = h * cv::Vec3d(cx + ox, cy + oy, 1.0);
          const double x = p[0] / p[2], y = p[1] / p[2];
          if (!(x >= 0 && y >= 0 && x < image.cols - 1 && y < image.rows - 1)) return false;
          sum += BilinearAt(image, x, y);
        }
      }
      (*values)[static_cast<size_t>(cy * cells + cx)] = sum / samples;
    }
  }
  return true;
}

// Otsu's split of the cell means: the threshold and the gap between the two class means.
void SplitDarkLight(std::vector<double> values, double* threshold, double* contrast) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  double total = 0.0;
  for (double v : values) total += v;
  double best = -1.0, low_sum = 0.0;
  *threshold = values.back() + 1.0;
  *contrast = 0.0;
  for (size_t k = 1; k < n; ++k) {
    low_sum += values[k - 1];
    const double w0 = static_cast<double>(k) / n, m0 = low_sum / k, m1 = (total - low_sum) / (n - k);
    const double between = w0 * (1.0 - w0) * (m1 - m0) * (m1 - m0);
    if (between > best) {
      best = between;
      *threshold = 0.5 * (values[k - 1] + values[k]);
      *contrast = m1 - m0;
    }
  }
}

// The (markerSize + 2)^2 cells read as light (true) or dark; false when the quad leaves
// the image or shows no code-like contrast.
bool ReadCells(const cv::Mat& image, const Quad& quad, int cells, bool centre_only, double min_contrast,
               std::vector<bool>* light) {
  std::vector<double> values;
  if (!SampleCells(image, quad, cells, centre_only, &values)) return false;
  double threshold = 0.0, contrast = 0.0;
  SplitDarkLight(values, &threshold, &contrast);
  if (contrast < min_contrast) return false;
  light->resize(values.size());
  for (size_t i = 0; i < values.size(); ++i) (*light)[i] = values[i] > threshold;
  return true;
}

int BorderErrors(const std::vector<bool>& light, int cells) {
  int errors = 0;
  for (int y = 0; y < cells; ++y)
    for (int x = 0; x < cells; ++x)
      if (x == 0 || y == 0 || x == cells - 1 || y == cells - 1) errors += light[static_cast<size_t>(y * cells + x)];
  return errors;
}

bool Identify(const cv::aruco::Dictionary& dictionary, const std::vector<bool>& light, double error_correction_rate,
              int* id, int* rotation, int* hamming) {
  const int bits = dictionary.markerSize, cells = bits + 2;
  cv::Mat code(bits, bits, CV_8UC1);
  for (int y = 0; y < bits; ++y)
    for (int x = 0; x < bits; ++x) code.at<uint8_t>(y, x) = light[static_cast<size_t>((y + 1) * cells + x + 1)] ? 1 : 0;
  if (!dictionary.identify(code, *id, *rotation, error_correction_rate)) return false;
  *hamming = dictionary.getDistanceToId(code, *id, true);
  return true;
}

// Reads the quad's code and refines its corners; on success the corners are rotated into
// the marker's canonical order. A quad that fails to decode but whose border reads almost
// all dark is refined and read again: the outline of a reduced image can place corners a
// pixel off, a quarter cell of a 30 px marker.
bool Decode(const Image& gray, const cv::Mat& image, const cv::aruco::Dictionary& dictionary,
            const FastSquareOptions& options, Quad* quad, MarkerDetection* detection) {
  const int bits = dictionary.markerSize, cells = bits + 2;
  const int max_border_errors = static_cast<int>(bits * bits * options.max_border_error_rate);
  // A quick look at the cell centres rejects most quads of the background.
  std::vector<bool> light;
  if (!ReadCells(image, *quad, cells, true, options.min_contrast, &light)) return false;
  if (BorderErrors(light, cells) > max_border_errors) return false;
  if (!ReadCells(image, *quad, cells, false, options.min_contrast, &light)) return false;
  const int border_errors = BorderErrors(light, cells);
  if (border_errors > max_border_errors) return false;
  int id = -1, rotation = 0, hamming = -1;
  bool identified = Identify(dictionary, light, options.error_correction_rate, &id, &rotation, &hamming);
  if (!identified && border_errors > options.max_border_errors_to_retry) return false;
  if (options.edge_fit) {
    EdgeFitOptions fit;
    fit.cells = cells;
    fit.iterations = options.edge_fit_iterations;
    fit.max_profiles_per_edge = options.edge_fit_profiles;
    fit.crossing_step_px = options.edge_fit_step_px;
    // Unrefined corners of a reduced image's outline can be pixels off: such a marker
    // is not reported rather than reported badly.
    if (!RefineCornersByEdgeFit(gray, quad, fit)) return false;
    if (!identified) {
      identified = ReadCells(image, *quad, cells, false, options.min_contrast, &light) &&
                   Identify(dictionary, light, options.error_correction_rate, &id, &rotation, &hamming);
    }
  }
  if (!identified) return false;
  const Quad seen = *quad;
  for (int j = 0; j < 4; ++j) (*quad)[j] = seen[(j + 4 - rotation) % 4];
  detection->id = id;
  detection->hamming = hamming;
  return true;
}

}  // namespace

std::vector<MarkerDetection> DetectSquaresFast(const Image& gray, const cv::aruco::Dictionary& dictionary,
                                               const FastSquareOptions& options, FastSquareWorkspace* workspace) {
  const cv::Mat image(gray.height, gray.width, CV_8UC1, const_cast<uint8_t*>(gray.pixels.data()));
  std::vector<std::pair<double, MarkerDetection>> decoded;  // perimeter, detection
  for (Quad quad : FindQuads(image, options, workspace)) {
    MarkerDetection detection;
    if (!Decode(gray, image, dictionary, options, &quad, &detection)) continue;
    detection.corners_px = quad;
    decoded.emplace_back(Perimeter(quad), detection);
  }
  // A marker's outline can be found twice (outer edge and the inside of its border ring):
  // keep the larger of overlapping quads with the same id.
  std::stable_sort(decoded.begin(), decoded.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<MarkerDetection> kept;
  for (const auto& [perimeter, detection] : decoded) {
    const Eigen::Vector2d centre = 0.25 * (detection.corners_px[0] + detection.corners_px[1] +
                                           detection.corners_px[2] + detection.corners_px[3]);
    const bool duplicate = std::any_of(kept.begin(), kept.end(), [&](const MarkerDetection& k) {
      const Eigen::Vector2d c = 0.25 * (k.corners_px[0] + k.corners_px[1] + k.corners_px[2] + k.corners_px[3]);
      return k.id == detection.id && (c - centre).norm() < perimeter / 8.0;
    });
    if (!duplicate) kept.push_back(detection);
  }
  return kept;
}

}  // namespace monotag
