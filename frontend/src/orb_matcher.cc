#include "monotag/frontend/orb_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace monotag {
namespace {

struct Best {
  int index = -1;
  int distance = std::numeric_limits<int>::max();
  int second = std::numeric_limits<int>::max();
};

std::vector<Best> BestMatches(const std::vector<OrbDescriptor>& from, const std::vector<OrbDescriptor>& to) {
  std::vector<Best> best(from.size());
  for (size_t i = 0; i < from.size(); ++i) {
    Best& b = best[i];
    for (size_t j = 0; j < to.size(); ++j) {
      const int d = HammingDistance(from[i], to[j]);
      if (d < b.distance) {
        b.second = b.distance;
        b.distance = d;
        b.index = static_cast<int>(j);
      } else if (d < b.second) {
        b.second = d;
      }
    }
  }
  return best;
}

}  // namespace

std::vector<DescriptorMatch> MatchBruteForce(const std::vector<OrbDescriptor>& first,
                                             const std::vector<OrbDescriptor>& second, const BruteForceOptions& options) {
  const std::vector<Best> forward = BestMatches(first, second);
  std::vector<Best> backward;
  if (options.mutual) backward = BestMatches(second, first);
  std::vector<DescriptorMatch> matches;
  for (size_t i = 0; i < forward.size(); ++i) {
    const Best& b = forward[i];
    if (b.index < 0 || b.distance > options.max_distance) continue;
    if (b.second != std::numeric_limits<int>::max() && b.distance > options.ratio * b.second) continue;
    if (options.mutual && backward[b.index].index != static_cast<int>(i)) continue;
    matches.push_back({static_cast<int>(i), b.index, b.distance});
  }
  return matches;
}

std::vector<DescriptorMatch> MatchByProjection(const std::vector<OrbKeypoint>& keypoints,
                                               const std::vector<OrbDescriptor>& descriptors,
                                               const std::vector<ProjectedPoint>& points,
                                               const ProjectionMatchOptions& options) {
  // A coarse grid over the keypoints so that each window visits only nearby cells: the
  // keypoints sorted by cell, each cell a range of that order.
  constexpr double kCell = 32.0;
  int max_x = 0, max_y = 0;
  std::vector<std::pair<int, int>> cell_of(keypoints.size());
  for (size_t i = 0; i < keypoints.size(); ++i) {
    cell_of[i] = {std::max(0, static_cast<int>(std::floor(keypoints[i].pixel.x() / kCell))),
                  std::max(0, static_cast<int>(std::floor(keypoints[i].pixel.y() / kCell)))};
    max_x = std::max(max_x, cell_of[i].first);
    max_y = std::max(max_y, cell_of[i].second);
  }
  const int cells_x = max_x + 1, cells_y = max_y + 1;
  std::vector<int> cell_start(static_cast<size_t>(cells_x) * cells_y + 1, 0);
  for (const auto& [x, y] : cell_of) ++cell_start[y * cells_x + x + 1];
  for (size_t c = 1; c < cell_start.size(); ++c) cell_start[c] += cell_start[c - 1];
  std::vector<int> by_cell(keypoints.size());
  {
    std::vector<int> next(cell_start.begin(), cell_start.end() - 1);
    for (size_t i = 0; i < keypoints.size(); ++i)
      by_cell[next[cell_of[i].second * cells_x + cell_of[i].first]++] = static_cast<int>(i);
  }
  std::vector<DescriptorMatch> claim(keypoints.size(), {-1, -1, std::numeric_limits<int>::max()});  // best per keypoint
  for (int p = 0; p < static_cast<int>(points.size()); ++p) {
    const ProjectedPoint& point = points[p];
    const double radius = options.radius_px * std::pow(options.scale_factor, point.predicted_octave);
    const int x0 = std::max(0, static_cast<int>(std::floor((point.pixel.x() - radius) / kCell)));
    const int x1 = std::min(cells_x - 1, static_cast<int>(std::floor((point.pixel.x() + radius) / kCell)));
    const int y0 = std::max(0, static_cast<int>(std::floor((point.pixel.y() - radius) / kCell)));
    const int y1 = std::min(cells_y - 1, static_cast<int>(std::floor((point.pixel.y() + radius) / kCell)));
    int best = -1, best_distance = std::numeric_limits<int>::max(), second = std::numeric_limits<int>::max();
    for (int gy = y0; gy <= y1; ++gy) {
      for (int gx = x0; gx <= x1; ++gx) {
        const int cell = gy * cells_x + gx;
        for (int j = cell_start[cell]; j < cell_start[cell + 1]; ++j) {
          const int k = by_cell[j];
          if (std::abs(keypoints[k].octave - point.predicted_octave) > options.octave_tolerance) continue;
          if ((keypoints[k].pixel - point.pixel).squaredNorm() > radius * radius) continue;
          const int d = HammingDistance(point.descriptor, descriptors[k]);
          if (d < best_distance) {
            second = best_distance;
            best_distance = d;
            best = k;
          } else if (d < second) {
            second = d;
          }
        }
      }
    }
    if (best < 0 || best_distance > options.max_distance) continue;
    if (second != std::numeric_limits<int>::max() && best_distance > options.ratio * second) continue;
    if (best_distance < claim[best].distance) claim[best] = {p, best, best_distance};
  }
  std::vector<DescriptorMatch> matches;
  for (const DescriptorMatch& match : claim)
    if (match.first >= 0) matches.push_back(match);
  std::sort(matches.begin(), matches.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return matches;
}

std::vector<DescriptorMatch> MatchEpipolar(const std::vector<OrbDescriptor>& descriptors1,
                                           const std::vector<Eigen::Vector3d>& bearings1,
                                           const std::vector<OrbDescriptor>& descriptors2,
                                           const std::vector<Eigen::Vector3d>& bearings2,
                                           const Rigid3d& second_from_first, const EpipolarMatchOptions& options) {
  const Eigen::Vector3d t = second_from_first.translation;
  const double sin_limit = std::sin(options.max_epipolar_angle_rad);
  std::map<int, DescriptorMatch> by_second;
  for (int i = 0; i < static_cast<int>(descriptors1.size()); ++i) {
    if (bearings1[i].squaredNorm() < 0.5) continue;  // not projectable
    // The epipolar plane in view 2 holds the translation and the rotated first ray.
    const Eigen::Vector3d normal = t.cross(second_from_first.rotation * bearings1[i]);
    if (normal.norm() < 1e-9) continue;
    const Eigen::Vector3d n = normal.normalized();
    int best = -1, best_distance = std::numeric_limits<int>::max(), second = std::numeric_limits<int>::max();
    for (int j = 0; j < static_cast<int>(descriptors2.size()); ++j) {
      if (bearings2[j].squaredNorm() < 0.5 || std::abs(n.dot(bearings2[j])) > sin_limit) continue;
      const int d = HammingDistance(descriptors1[i], descriptors2[j]);
      if (d < best_distance) {
        second = best_distance;
        best_distance = d;
        best = j;
      } else if (d < second) {
        second = d;
      }
    }
    if (best < 0 || best_distance > options.max_distance) continue;
    if (second != std::numeric_limits<int>::max() && best_distance > options.ratio * second) continue;
    const auto claim = by_second.find(best);
    if (claim == by_second.end() || best_distance < claim->second.distance) by_second[best] = {i, best, best_distance};
  }
  std::vector<DescriptorMatch> matches;
  for (const auto& [j, match] : by_second) matches.push_back(match);
  std::sort(matches.begin(), matches.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return matches;
}

}  // namespace monotag
