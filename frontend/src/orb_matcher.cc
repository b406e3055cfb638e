#include "monotag/frontend/orb_matcher.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>

namespace monotag {
namespace {

struct Best {
  int index = -1;
  int distance = std::numeric_limits<int>::max();
  int second = std::numeric_limits<int>::max();
};

void Update(Best* b, int index, int d) {
  if (d < b->distance) {
    b->second = b->distance;
    b->distance = d;
    b->index = index;
  } else if (d < b->second) {
    b->second = d;
  }
}

// Descriptor distances: the portable bit count, and POPCNT where the CPU has it (every
// x86-64 CPU since about 2008; the build targets baseline x86-64, which lacks it). The
// matchers below are instantiated with each and the choice is made once at run time; both
// count the same bits, so results are identical.
struct PortableDistance {
  static int Of(const OrbDescriptor& a, const OrbDescriptor& b) { return HammingDistance(a, b); }
};

#if defined(__x86_64__) && defined(__GNUC__)
#define MONOTAG_POPCNT_DISPATCH 1
struct PopcntDistance {
  [[gnu::always_inline]] static inline int Of(const OrbDescriptor& a, const OrbDescriptor& b) {
    return HammingDistanceWith(a, b, [](uint64_t x) { return __builtin_popcountll(x); });
  }
};

bool CpuHasPopcnt() {
  static const bool has = __builtin_cpu_supports("popcnt");
  return has;
}
#endif

// The best and second-best match of every `from` descriptor among `to`, and with
// `backward`, of every `to` descriptor among `from` from the same distances (each direction
// sees its candidates in index order, as two separate passes would).
template <typename Distance>
[[gnu::always_inline]] inline std::vector<Best> BestMatches(const std::vector<OrbDescriptor>& from,
                                                            const std::vector<OrbDescriptor>& to,
                                                            std::vector<Best>* backward) {
  std::vector<Best> best(from.size());
  if (backward) backward->assign(to.size(), Best());
  for (size_t i = 0; i < from.size(); ++i) {
    Best& b = best[i];
    for (size_t j = 0; j < to.size(); ++j) {
      const int d = Distance::Of(from[i], to[j]);
      Update(&b, static_cast<int>(j), d);
      if (backward) Update(&(*backward)[j], static_cast<int>(i), d);
    }
  }
  return best;
}

template <typename Distance>
[[gnu::always_inline]] inline std::vector<DescriptorMatch> MatchBruteForceWith(const std::vector<OrbDescriptor>& first,
                                                                               const std::vector<OrbDescriptor>& second,
                                                                               const BruteForceOptions& options) {
  std::vector<Best> backward;
  const std::vector<Best> forward = BestMatches<Distance>(first, second, options.mutual ? &backward : nullptr);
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

template <typename Distance>
[[gnu::always_inline]] inline std::vector<DescriptorMatch> MatchByProjectionWith(
    const std::vector<OrbKeypoint>& keypoints, const std::vector<OrbDescriptor>& descriptors,
    const std::vector<ProjectedPoint>& points, const ProjectionMatchOptions& options) {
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
  // Each keypoint's index, octave, pixel and descriptor copied in cell order: a window reads
  // them contiguously.
  std::vector<int> by_cell(keypoints.size()), octave_by_cell(keypoints.size());
  std::vector<Eigen::Vector2d> pixel_by_cell(keypoints.size());
  std::vector<OrbDescriptor> descriptor_by_cell(keypoints.size());
  {
    std::vector<int> next(cell_start.begin(), cell_start.end() - 1);
    for (size_t i = 0; i < keypoints.size(); ++i) {
      const int j = next[cell_of[i].second * cells_x + cell_of[i].first]++;
      by_cell[j] = static_cast<int>(i);
      octave_by_cell[j] = keypoints[i].octave;
      pixel_by_cell[j] = keypoints[i].pixel;
      descriptor_by_cell[j] = descriptors[i];
    }
  }
  // Keypoints come level by level from the extractor, so each cell's range is sorted by
  // octave too: a window then scans only the octaves it accepts, in the same order as a scan
  // of the whole cell with the octave test. Other inputs keep that scan.
  const bool by_octave =
      (keypoints.empty() || keypoints.front().octave >= 0) &&
      std::is_sorted(keypoints.begin(), keypoints.end(),
                     [](const OrbKeypoint& a, const OrbKeypoint& b) { return a.octave < b.octave; });
  int levels = 1;
  for (const OrbKeypoint& k : keypoints) levels = std::max(levels, k.octave + 1);
  std::vector<int> octave_start;  // per cell, levels + 1 bounds into the cell's range
  if (by_octave) {
    octave_start.resize(static_cast<size_t>(cells_x) * cells_y * (levels + 1));
    for (int cell = 0; cell < cells_x * cells_y; ++cell) {
      int j = cell_start[cell];
      for (int octave = 0; octave <= levels; ++octave) {
        while (j < cell_start[cell + 1] && octave_by_cell[j] < octave) ++j;
        octave_start[static_cast<size_t>(cell) * (levels + 1) + octave] = j;
      }
    }
  }
  std::array<double, 16> radius_at_octave;
  for (int octave = 0; octave < 16; ++octave) radius_at_octave[octave] = options.radius_px * std::pow(options.scale_factor, octave);
  std::vector<DescriptorMatch> claim(keypoints.size(), {-1, -1, std::numeric_limits<int>::max()});  // best per keypoint
  for (int p = 0; p < static_cast<int>(points.size()); ++p) {
    const ProjectedPoint& point = points[p];
    const double radius = point.predicted_octave >= 0 && point.predicted_octave < 16
                              ? radius_at_octave[point.predicted_octave]
                              : options.radius_px * std::pow(options.scale_factor, point.predicted_octave);
    const int x0 = std::max(0, static_cast<int>(std::floor((point.pixel.x() - radius) / kCell)));
    const int x1 = std::min(cells_x - 1, static_cast<int>(std::floor((point.pixel.x() + radius) / kCell)));
    const int y0 = std::max(0, static_cast<int>(std::floor((point.pixel.y() - radius) / kCell)));
    const int y1 = std::min(cells_y - 1, static_cast<int>(std::floor((point.pixel.y() + radius) / kCell)));
    int best = -1, best_distance = std::numeric_limits<int>::max(), second = std::numeric_limits<int>::max();
    for (int gy = y0; gy <= y1; ++gy) {
      for (int gx = x0; gx <= x1; ++gx) {
        const int cell = gy * cells_x + gx;
        int begin = cell_start[cell], end = cell_start[cell + 1];
        if (by_octave) {
          const int lowest = std::max(0, point.predicted_octave - options.octave_tolerance);
          const int highest = std::min(levels - 1, point.predicted_octave + options.octave_tolerance);
          if (lowest > highest) continue;
          const int* bounds = octave_start.data() + static_cast<size_t>(cell) * (levels + 1);
          begin = bounds[lowest];
          end = bounds[highest + 1];
        }
        for (int j = begin; j < end; ++j) {
          if (!by_octave && std::abs(octave_by_cell[j] - point.predicted_octave) > options.octave_tolerance) continue;
          if ((pixel_by_cell[j] - point.pixel).squaredNorm() > radius * radius) continue;
          const int d = Distance::Of(point.descriptor, descriptor_by_cell[j]);
          if (d < best_distance) {
            second = best_distance;
            best_distance = d;
            best = by_cell[j];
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

template <typename Distance>
[[gnu::always_inline]] inline std::vector<DescriptorMatch> MatchEpipolarWith(
    const std::vector<OrbDescriptor>& descriptors1, const std::vector<Eigen::Vector3d>& bearings1,
    const std::vector<OrbDescriptor>& descriptors2, const std::vector<Eigen::Vector3d>& bearings2,
    const Rigid3d& second_from_first, const EpipolarMatchOptions& options) {
  const Eigen::Vector3d t = second_from_first.translation;
  const double sin_limit = std::sin(options.max_epipolar_angle_rad);
  // The second view's projectable bearings in single-precision columns: a first pass over
  // them in float keeps every bearing within the limit plus a margin far above float
  // rounding (unit vectors: ~1e-7), the exact test in double then decides as before.
  const int n2 = static_cast<int>(descriptors2.size());
  std::vector<int> projectable;
  std::vector<float> bx, by, bz;
  for (int j = 0; j < n2; ++j) {
    if (bearings2[j].squaredNorm() < 0.5) continue;
    projectable.push_back(j);
    bx.push_back(static_cast<float>(bearings2[j].x()));
    by.push_back(static_cast<float>(bearings2[j].y()));
    bz.push_back(static_cast<float>(bearings2[j].z()));
  }
  const float coarse_limit = static_cast<float>(sin_limit) + 1e-4f;
  std::vector<uint8_t> inside(projectable.size() + 8, 0);  // padded for the 8-byte reads
  std::vector<int> near;
  std::map<int, DescriptorMatch> by_second;
  for (int i = 0; i < static_cast<int>(descriptors1.size()); ++i) {
    if (bearings1[i].squaredNorm() < 0.5) continue;  // not projectable
    // The epipolar plane in view 2 holds the translation and the rotated first ray.
    const Eigen::Vector3d normal = t.cross(second_from_first.rotation * bearings1[i]);
    if (normal.norm() < 1e-9) continue;
    const Eigen::Vector3d n = normal.normalized();
    const float nx = static_cast<float>(n.x()), ny = static_cast<float>(n.y()), nz = static_cast<float>(n.z());
    // A branch-free pass the compiler vectorises, then the few bearings inside, 8 at a time.
    for (size_t c = 0; c < projectable.size(); ++c)
      inside[c] = std::abs(nx * bx[c] + ny * by[c] + nz * bz[c]) <= coarse_limit;
    near.clear();
    for (size_t c = 0; c < projectable.size(); c += 8) {
      uint64_t any;
      std::memcpy(&any, inside.data() + c, 8);
      if (any == 0) continue;
      for (size_t k = c; k < c + 8 && k < projectable.size(); ++k)
        if (inside[k]) near.push_back(projectable[k]);
    }
    int best = -1, best_distance = std::numeric_limits<int>::max(), second = std::numeric_limits<int>::max();
    for (const int j : near) {
      if (std::abs(n.dot(bearings2[j])) > sin_limit) continue;
      const int d = Distance::Of(descriptors1[i], descriptors2[j]);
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

#ifdef MONOTAG_POPCNT_DISPATCH
__attribute__((target("popcnt"))) std::vector<DescriptorMatch> MatchBruteForcePopcnt(
    const std::vector<OrbDescriptor>& first, const std::vector<OrbDescriptor>& second,
    const BruteForceOptions& options) {
  return MatchBruteForceWith<PopcntDistance>(first, second, options);
}

__attribute__((target("popcnt"))) std::vector<DescriptorMatch> MatchByProjectionPopcnt(
    const std::vector<OrbKeypoint>& keypoints, const std::vector<OrbDescriptor>& descriptors,
    const std::vector<ProjectedPoint>& points, const ProjectionMatchOptions& options) {
  return MatchByProjectionWith<PopcntDistance>(keypoints, descriptors, points, options);
}

__attribute__((target("popcnt"))) std::vector<DescriptorMatch> MatchEpipolarPopcnt(
    const std::vector<OrbDescriptor>& descriptors1, const std::vector<Eigen::Vector3d>& bearings1,
    const std::vector<OrbDescriptor>& descriptors2, const std::vector<Eigen::Vector3d>& bearings2,
    const Rigid3d& second_from_first, const EpipolarMatchOptions& options) {
  return MatchEpipolarWith<PopcntDistance>(descriptors1, bearings1, descriptors2, bearings2, second_from_first,
                                           options);
}
#endif

}  // namespace

std::vector<DescriptorMatch> MatchBruteForce(const std::vector<OrbDescriptor>& first,
                                             const std::vector<OrbDescriptor>& second, const BruteForceOptions& options) {
#ifdef MONOTAG_POPCNT_DISPATCH
  if (CpuHasPopcnt()) return MatchBruteForcePopcnt(first, second, options);
#endif
  return MatchBruteForceWith<PortableDistance>(first, second, options);
}

std::vector<DescriptorMatch> MatchByProjection(const std::vector<OrbKeypoint>& keypoints,
                                               const std::vector<OrbDescriptor>& descriptors,
                                               const std::vector<ProjectedPoint>& points,
                                               const ProjectionMatchOptions& options) {
#ifdef MONOTAG_POPCNT_DISPATCH
  if (CpuHasPopcnt()) return MatchByProjectionPopcnt(keypoints, descriptors, points, options);
#endif
  return MatchByProjectionWith<PortableDistance>(keypoints, descriptors, points, options);
}

std::vector<DescriptorMatch> MatchEpipolar(const std::vector<OrbDescriptor>& descriptors1,
                                           const std::vector<Eigen::Vector3d>& bearings1,
                                           const std::vector<OrbDescriptor>& descriptors2,
                                           const std::vector<Eigen::Vector3d>& bearings2,
                                           const Rigid3d& second_from_first, const EpipolarMatchOptions& options) {
#ifdef MONOTAG_POPCNT_DISPATCH
  if (CpuHasPopcnt()) return MatchEpipolarPopcnt(descriptors1, bearings1, descriptors2, bearings2, second_from_first, options);
#endif
  return MatchEpipolarWith<PortableDistance>(descriptors1, bearings1, descriptors2, bearings2, second_from_first,
                                             options);
}

}  // namespace monotag
