#include "monotag/frontend/corner_refinement.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>

namespace monotag {
namespace {

double Bilinear(const Image& image, const Eigen::Vector2d& p) {
  const int x0 = static_cast<int>(std::floor(p.x())), y0 = static_cast<int>(std::floor(p.y()));
  const double ax = p.x() - x0, ay = p.y() - y0;
  const uint8_t* r0 = image.row(y0);
  const uint8_t* r1 = image.row(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

struct Line {
  Eigen::Vector2d point, direction;
};

bool Intersect(const Line& a, const Line& b, Eigen::Vector2d* out) {
  // a.point + s a.dir = b.point + t b.dir
  Eigen::Matrix2d m;
  m << a.direction, -b.direction;
  if (std::abs(m.determinant()) < 1e-9) return false;
  const Eigen::Vector2d st = m.inverse() * (b.point - a.point);
  *out = a.point + st(0) * a.direction;
  return true;
}

// Total least squares: the line through the centroid along the principal direction.
Line FitLine(const std::vector<Eigen::Vector2d>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& q : points) mean += q;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const auto& q : points) scatter += (q - mean) * (q - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(scatter);
  return {mean, solver.eigenvectors().col(1)};
}

}  // namespace

bool RefineCornersByEdgeFit(const Image& gray, std::array<Eigen::Vector2d, 4>* corners_inout,
                            const EdgeFitOptions& options) {
  std::array<Eigen::Vector2d, 4> corners = *corners_inout;
  double min_side = 1e9;
  for (int k = 0; k < 4; ++k) min_side = std::min(min_side, (corners[k] - corners[(k + 1) % 4]).norm());
  const double cell = min_side / options.cells;
  if (cell < options.min_cell_px) return false;
  // Plateau distance: well inside the border cell and the quiet zone (>= 1 cell each).
  const double reach = std::clamp(0.6 * cell, 0.8, 2.5);
  const double margin = reach + 3.0;
  for (const auto& c : corners) {
    if (c.x() < margin || c.y() < margin || c.x() > gray.width - 1 - margin || c.y() > gray.height - 1 - margin)
      return false;
  }

  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    const Eigen::Vector2d centre = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
    std::array<Line, 4> lines;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d a = corners[k], b = corners[(k + 1) % 4];
      const double length = (b - a).norm();
      const Eigen::Vector2d tangent = (b - a) / length;
      Eigen::Vector2d normal(-tangent.y(), tangent.x());
      if ((a - centre).dot(normal) < 0) normal = -normal;  // outwards, towards the light side
      const int samples = std::clamp(static_cast<int>(length / 1.5), 6, options.max_profiles_per_edge);
      std::vector<Eigen::Vector2d> points;
      // Stay clear of the corners, where the neighbouring edge bends the profile, but come
      // close to them: under lens distortion edges curve, and extrapolating a line fitted
      // to the middle of an edge misses the corner.
      const double s_min = std::clamp((reach + 1.5) / length, 0.05, 0.2);
      for (int i = 0; i < samples; ++i) {
        const double s = s_min + (1.0 - 2.0 * s_min) * i / (samples - 1);
        const Eigen::Vector2d p = a + s * (b - a);
        auto level_at = [&](double from, double to) {
          double sum = 0.0;
          int n = 0;
          for (double t = from; t <= to + 1e-9; t += 0.1, ++n) sum += Bilinear(gray, p + t * normal);
          return sum / n;
        };
        const double dark = level_at(-reach, -reach + 0.2);
        const double light = level_at(reach - 0.2, reach);
        if (light - dark < 20.0) continue;  // no usable contrast (occlusion, glare)
        const double level = 0.5 * (dark + light);
        // The crossing nearest to the current estimate, walking outwards and inwards.
        const double step = options.crossing_step_px;
        double best = 1e9;
        double previous_t = -reach, previous = Bilinear(gray, p - reach * normal);
        for (double t = -reach + step; t <= reach + 1e-9; t += step) {
          const double current = Bilinear(gray, p + t * normal);
          if (previous < level && current >= level) {
            const double crossing = previous_t + step * (level - previous) / (current - previous);
            if (std::abs(crossing) < std::abs(best)) best = crossing;
          }
          previous = current;
          previous_t = t;
        }
        if (std::abs(best) <= reach) points.push_back(p + best * normal);
      }
      if (points.size() < 4) return false;
      lines[k] = FitLine(points);
      // One robust pass: drop crossings off the line (texture, a neighbour's edge) and refit.
      std::vector<Eigen::Vector2d> inliers;
      const Eigen::Vector2d line_normal(-lines[k].direction.y(), lines[k].direction.x());
      for (const auto& q : points)
        if (std::abs((q - lines[k].point).dot(line_normal)) < 0.3) inliers.push_back(q);
      if (inliers.size() < 4) return false;
      lines[k] = FitLine(inliers);
    }
    std::array<Eigen::Vector2d, 4> refined;
    for (int k = 0; k < 4; ++k) {
      // Corner k joins edge k-1 (corner k-1 -> k) and edge k (corner k -> k+1).
      if (!Intersect(lines[(k + 3) % 4], lines[k], &refined[k])) return false;
    }
    corners = refined;
  }
  // Contour corners can be cut by several px at a sharp corner; beyond a cell it is no refinement.
  const double max_move = std::max(3.0, cell);
  for (int k = 0; k < 4; ++k) {
    if ((corners[k] - (*corners_inout)[k]).norm() > max_move) return false;
  }
  *corners_inout = corners;
  return true;
}

}  // namespace monotag
