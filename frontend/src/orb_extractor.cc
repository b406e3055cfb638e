#include "monotag/frontend/orb_extractor.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <cstring>
#include <random>
#include <thread>

#include "image_convert.h"
#include "monotag/core/angles.h"
#include "monotag/core/errors.h"

namespace monotag {
namespace {

struct Candidate {
  float x, y;  // level coordinates
  float response;
};

// Quadtree distribution: split the most crowded node until there are `quota` nodes (or
// nothing left to split), then keep the strongest keypoint of each node.
std::vector<Candidate> Distribute(const std::vector<Candidate>& candidates, float x0, float y0, float x1, float y1,
                                  int quota) {
  struct Node {
    float x0, y0, x1, y1;
    std::vector<int> members;
  };
  std::vector<Node> nodes(1, Node{x0, y0, x1, y1, {}});
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) nodes[0].members.push_back(i);
  while (static_cast<int>(nodes.size()) < quota) {
    int crowded = -1;
    for (int i = 0; i < static_cast<int>(nodes.size()); ++i) {
      const Node& n = nodes[i];
      if (n.members.size() > 1 && n.x1 - n.x0 > 1.0f &&
          (crowded < 0 || n.members.size() > nodes[crowded].members.size()))
        crowded = i;
    }
    if (crowded < 0) break;
    const Node parent = nodes[crowded];
    const float mx = 0.5f * (parent.x0 + parent.x1), my = 0.5f * (parent.y0 + parent.y1);
    Node children[4] = {{parent.x0, parent.y0, mx, my, {}},
                        {mx, parent.y0, parent.x1, my, {}},
                        {parent.x0, my, mx, parent.y1, {}},
                        {mx, my, parent.x1, parent.y1, {}}};
    for (int m : parent.members) {
      const Candidate& c = candidates[m];
      children[(c.x >= mx ? 1 : 0) + (c.y >= my ? 2 : 0)].members.push_back(m);
    }
    nodes.erase(nodes.begin() + crowded);
    for (Node& child : children)
      if (!child.members.empty()) nodes.push_back(std::move(child));
  }
  std::vector<Candidate> kept;
  for (const Node& n : nodes) {
    int best = n.members.front();
    for (int m : n.members)
      if (candidates[m].response > candidates[best].response) best = m;
    kept.push_back(candidates[best]);
  }
  if (static_cast<int>(kept.size()) > quota) {
    std::stable_sort(kept.begin(), kept.end(), [](const Candidate& a, const Candidate& b) { return a.response > b.response; });
    kept.resize(quota);
  }
  return kept;
}

constexpr int kOrientationBins = 30;

// Orientation by the intensity centroid of a disc of radius r (half widths per row given).
float IntensityCentroidAngle(const cv::Mat& image, int cx, int cy, int r, const std::vector<int>& half_width) {
  int m01 = 0, m10 = 0;  // at most 31 * 31 * 15 * 255: fits an int
  for (int v = -r; v <= r; ++v) {
    const int half = half_width[v + r];
    const uint8_t* row = image.ptr<uint8_t>(cy + v);
    int row_sum = 0;
    for (int u = -half; u <= half; ++u) {
      const int value = row[cx + u];
      m10 += u * value;
      row_sum += value;
    }
    m01 += v * row_sum;
  }
  return static_cast<float>(std::atan2(static_cast<double>(m01), static_cast<double>(m10)));
}

// Per-level quotas: a geometric series in 1/scale, the remainder on the last level.
std::vector<int> LevelQuotas(const OrbOptions& o) {
  const double factor = 1.0 / o.scale_factor;
  std::vector<int> quota(o.num_levels);
  double level_share = o.num_features * (1.0 - factor) / (1.0 - std::pow(factor, o.num_levels));
  int assigned = 0;
  for (int level = 0; level + 1 < o.num_levels; ++level) {
    quota[level] = static_cast<int>(std::lround(level_share));
    assigned += quota[level];
    level_share *= factor;
  }
  quota[o.num_levels - 1] = std::max(0, o.num_features - assigned);
  return quota;
}

// Each level from the previous one, until a level is too small for a cell inside the border;
// with skipped levels the first is an area-averaged reduction of the image.
std::vector<cv::Mat> BuildPyramid(const Image& gray, const OrbOptions& o, int first_level) {
  std::vector<cv::Mat> pyramid = {MatView(gray)};
  if (first_level > 0) {
    const double scale = std::pow(o.scale_factor, first_level);
    cv::Mat reduced;
    cv::resize(pyramid[0], reduced,
               cv::Size(static_cast<int>(std::lround(gray.width / scale)), static_cast<int>(std::lround(gray.height / scale))),
               0, 0, cv::INTER_AREA);
    pyramid[0] = reduced;
  }
  for (int level = 1; level < o.num_levels; ++level) {
    const double scale = std::pow(o.scale_factor, first_level + level);
    const cv::Size size(static_cast<int>(std::lround(gray.width / scale)), static_cast<int>(std::lround(gray.height / scale)));
    if (size.width <= 2 * o.edge_threshold + o.cell_px || size.height <= 2 * o.edge_threshold + o.cell_px) break;
    cv::Mat smaller;
    cv::resize(pyramid.back(), smaller, size, 0, 0, cv::INTER_LINEAR);
    pyramid.push_back(smaller);
  }
  return pyramid;
}

}  // namespace

int OrbOptions::FirstLevelFor(int width) const {
  if (first_level >= 0) return first_level;
  int level = 0;
  while (width / std::pow(scale_factor, level) > kWidestFirstLevel + 0.5) ++level;
  return level;
}

void OrbOptions::Validate() const {
  if (num_features < 1) throw ConfigError("orb.num_features must be >= 1");
  if (num_levels < 1 || num_levels > 16) throw ConfigError("orb.num_levels must be in [1, 16]");
  if (first_level < -1 || first_level > 8) throw ConfigError("orb.first_level must be in [-1, 8]");
  if (!(scale_factor > 1.0 && scale_factor < 2.0)) throw ConfigError("orb.scale_factor must be in (1, 2)");
  if (fast_min_threshold < 1 || fast_threshold < fast_min_threshold)
    throw ConfigError("orb: need 1 <= fast_min_threshold <= fast_threshold");
  if (cell_px < 8) throw ConfigError("orb.cell_px must be >= 8");
  if (edge_threshold < patch_radius + 3) throw ConfigError("orb.edge_threshold must exceed patch_radius + 2");
}

OrbExtractor::OrbExtractor(const OrbOptions& options) : options_(options) {
  options_.Validate();
  // BRIEF's G II sampling: both points of a pair from an isotropic Gaussian of sigma S/5,
  // kept inside the patch disc so that any rotation stays inside it.
  std::mt19937 rng(0x0b71ef);
  std::normal_distribution<double> gaussian(0.0, (2 * options_.patch_radius + 1) / 5.0);
  const double r = options_.patch_radius - 0.5;
  auto draw = [&](int8_t* x, int8_t* y) {
    double px, py;
    do {
      px = gaussian(rng);
      py = gaussian(rng);
    } while (px * px + py * py > r * r);
    *x = static_cast<int8_t>(std::lround(px));
    *y = static_cast<int8_t>(std::lround(py));
  };
  pattern_.resize(256);
  for (auto& pair : pattern_) {
    draw(&pair[0], &pair[1]);
    do draw(&pair[2], &pair[3]);
    while (pair[0] == pair[2] && pair[1] == pair[3]);
  }
  steered_.resize(kOrientationBins);
  for (int bin = 0; bin < kOrientationBins; ++bin) {
    const double angle = 2.0 * kPi * bin / kOrientationBins;
    const double c = std::cos(angle), s = std::sin(angle);
    for (int i = 0; i < 256; ++i) {
      const auto& p = pattern_[i];
      for (int k = 0; k < 4; k += 2) {
        steered_[bin][i][k] = static_cast<int8_t>(std::lround(p[k] * c - p[k + 1] * s));
        steered_[bin][i][k + 1] = static_cast<int8_t>(std::lround(p[k] * s + p[k + 1] * c));
      }
    }
  }
  const int radius = options_.patch_radius;
  for (int v = -radius; v <= radius; ++v)
    disc_half_width_.push_back(static_cast<int>(std::floor(std::sqrt(static_cast<double>(radius * radius - v * v)))));
}

OrbFeatures OrbExtractor::Extract(const Image& gray, const Image* mask, const Camera* camera) const {
  MONOTAG_CHECK(gray.channels == 1, "ORB extraction needs a gray image");
  MONOTAG_CHECK(!mask || (mask->width == gray.width && mask->height == gray.height), "ORB mask size differs");
  const OrbOptions& o = options_;
  OrbFeatures features;

  const std::vector<int> quota = LevelQuotas(o);
  // The pyramid first, then the levels in parallel: each writes only its own slot, joined
  // in level order, so the output is the same for any thread count.
  const int first_level = o.FirstLevelFor(gray.width);
  const std::vector<cv::Mat> pyramid = BuildPyramid(gray, o, first_level);
  std::vector<OrbFeatures> per_level(pyramid.size());
  auto extract_level = [&](int level) {
    const cv::Mat& level_image = pyramid[level];
    const double scale = std::pow(o.scale_factor, first_level + level);
    const double scale_x = static_cast<double>(gray.width) / level_image.cols;
    const double scale_y = static_cast<double>(gray.height) / level_image.rows;
    OrbFeatures& out = per_level[level];
    // FAST once per level at the normal threshold; cells left without a corner are searched
    // again at the low threshold (most cells of a textured image need no second pass).
    const cv::Rect area(o.edge_threshold - 3, o.edge_threshold - 3, level_image.cols - 2 * (o.edge_threshold - 3),
                        level_image.rows - 2 * (o.edge_threshold - 3));
    const int cells_x = (area.width + o.cell_px - 1) / o.cell_px, cells_y = (area.height + o.cell_px - 1) / o.cell_px;
    std::vector<char> cell_has_corner(static_cast<size_t>(cells_x) * cells_y, 0);
    std::vector<Candidate> candidates;
    auto keep = [&](const cv::KeyPoint& k, int offset_x, int offset_y) {
      const float kx = k.pt.x + offset_x, ky = k.pt.y + offset_y;
      if (kx < o.edge_threshold || ky < o.edge_threshold || kx >= level_image.cols - o.edge_threshold ||
          ky >= level_image.rows - o.edge_threshold)
        return;
      if (mask) {
        const int mx = std::clamp(static_cast<int>(std::lround((kx + 0.5) * scale_x - 0.5)), 0, gray.width - 1);
        const int my = std::clamp(static_cast<int>(std::lround((ky + 0.5) * scale_y - 0.5)), 0, gray.height - 1);
        if (mask->at(mx, my) == 0) return;
      }
      candidates.push_back({kx, ky, k.response});
    };
    std::vector<cv::KeyPoint> found;
    cv::FAST(level_image(area), found, o.fast_threshold, true);
    for (const cv::KeyPoint& k : found) {
      cell_has_corner[static_cast<int>(k.pt.y) / o.cell_px * cells_x + static_cast<int>(k.pt.x) / o.cell_px] = 1;
      keep(k, area.x, area.y);
    }
    for (int cy = 0; cy < cells_y; ++cy) {
      for (int cx = 0; cx < cells_x; ++cx) {
        if (cell_has_corner[cy * cells_x + cx]) continue;
        // The cell plus FAST's 3 px ring on each side that lies inside the searched area.
        const int x0 = std::max(0, cx * o.cell_px - 3), y0 = std::max(0, cy * o.cell_px - 3);
        const int x1 = std::min(area.width, (cx + 1) * o.cell_px + 3), y1 = std::min(area.height, (cy + 1) * o.cell_px + 3);
        if (x1 - x0 < 7 || y1 - y0 < 7) continue;
        std::vector<cv::KeyPoint> weak;
        cv::FAST(level_image(cv::Rect(area.x + x0, area.y + y0, x1 - x0, y1 - y0)), weak, o.fast_min_threshold, true);
        for (const cv::KeyPoint& k : weak) {
          const int kx = static_cast<int>(k.pt.x) + x0, ky = static_cast<int>(k.pt.y) + y0;
          if (kx / o.cell_px != cx || ky / o.cell_px != cy) continue;  // the ring belongs to neighbours
          keep(k, area.x + x0, area.y + y0);
        }
      }
    }
    if (candidates.empty() || quota[level] == 0) return;
    const std::vector<Candidate> kept =
        Distribute(candidates, static_cast<float>(o.edge_threshold), static_cast<float>(o.edge_threshold),
                   static_cast<float>(level_image.cols - o.edge_threshold),
                   static_cast<float>(level_image.rows - o.edge_threshold), quota[level]);

    cv::Mat blurred;
    cv::GaussianBlur(level_image, blurred, cv::Size(7, 7), 2, 2, cv::BORDER_REFLECT_101);
    // The steered pairs as offsets into this level's rows: no multiply per test.
    const int step = static_cast<int>(blurred.step);
    std::vector<std::array<int, 512>> offsets(kOrientationBins);
    for (int bin = 0; bin < kOrientationBins; ++bin)
      for (int bit = 0; bit < 256; ++bit) {
        const auto& p = steered_[bin][bit];
        offsets[bin][2 * bit] = p[1] * step + p[0];
        offsets[bin][2 * bit + 1] = p[3] * step + p[2];
      }
    for (const Candidate& c : kept) {
      const int cx = static_cast<int>(std::lround(c.x)), cy = static_cast<int>(std::lround(c.y));
      OrbKeypoint keypoint;
      keypoint.angle_rad = IntensityCentroidAngle(level_image, cx, cy, o.patch_radius, disc_half_width_);
      keypoint.octave = first_level + level;
      keypoint.response = c.response;
      keypoint.scale = static_cast<float>(scale);
      // Level pixel centres map to level-0 pixel centres through the pyramid's scaling: the
      // level's rounded size, not the nominal factor (chained resizes telescope to it).
      keypoint.pixel = Eigen::Vector2d((c.x + 0.5) * scale_x - 0.5, (c.y + 0.5) * scale_y - 0.5);
      double turns = keypoint.angle_rad / (2.0 * kPi);
      turns -= std::floor(turns);
      const int* pair = offsets[static_cast<int>(std::lround(turns * kOrientationBins)) % kOrientationBins].data();
      const uint8_t* centre = blurred.ptr<uint8_t>(cy) + cx;
      OrbDescriptor descriptor;
      for (int byte = 0; byte < 32; ++byte, pair += 16) {
        unsigned value = 0;
        for (int bit = 0; bit < 8; ++bit) value |= static_cast<unsigned>(centre[pair[2 * bit]] < centre[pair[2 * bit + 1]]) << bit;
        descriptor[byte] = static_cast<uint8_t>(value);
      }
      out.keypoints.push_back(keypoint);
      out.descriptors.push_back(descriptor);
      if (camera) {
        const auto ray = camera->Unproject(keypoint.pixel);
        out.bearings.push_back(ray ? *ray : Eigen::Vector3d::Zero());
      }
    }
    };
  const int levels = static_cast<int>(pyramid.size());
  if (o.num_threads <= 1 || levels == 1) {
    for (int level = 0; level < levels; ++level) extract_level(level);
  } else {
    // Level 0 holds about a third of the work: one thread takes it and the small levels.
    std::thread helper([&] {
      for (int level = 1; level < levels; level += 2) extract_level(level);
    });
    for (int level = 0; level < levels; level += 2) extract_level(level);
    helper.join();
  }
  for (OrbFeatures& level : per_level) {
    features.keypoints.insert(features.keypoints.end(), level.keypoints.begin(), level.keypoints.end());
    features.descriptors.insert(features.descriptors.end(), level.descriptors.begin(), level.descriptors.end());
    features.bearings.insert(features.bearings.end(), level.bearings.begin(), level.bearings.end());
  }
  return features;
}

Image MakeExclusionMask(int width, int height, const std::vector<std::array<Eigen::Vector2d, 4>>& regions,
                        double padding_px) {
  if (padding_px < 0) padding_px = std::max(8.0, 0.012 * std::hypot(width, height));
  Image mask(width, height, 1, 255);
  cv::Mat view = MatView(mask);
  for (const auto& region : regions) {
    std::vector<cv::Point2f> points;
    for (const auto& p : region) points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    std::vector<cv::Point2f> hull;
    cv::convexHull(points, hull);
    std::vector<cv::Point> polygon;
    for (const auto& p : hull) polygon.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::fillConvexPoly(view, polygon, cv::Scalar(0));
    // Padding: a thick outline of the hull.
    cv::polylines(view, polygon, true, cv::Scalar(0), std::max(1, static_cast<int>(std::lround(2 * padding_px))));
  }
  return mask;
}

}  // namespace monotag
