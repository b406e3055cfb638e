#pragma once
// ORB features (docs/method.md): an 8-level pyramid (scale 1.2), FAST per grid cell with a
// threshold of 20 and a retry at 7, quadtree distribution to the per-level quota of 2000
// keypoints in all, intensity-centroid orientation, and steered BRIEF descriptors of 256
// bits over a pattern drawn once from a seeded Gaussian (BRIEF's G II sampling), steered in
// 12 degree steps as the ORB paper does. Masked
// pixels (marker interiors, wrists, caller regions) are removed before the quotas.

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "monotag/core/camera.h"
#include "monotag/core/descriptor.h"
#include "monotag/core/image.h"

namespace monotag {

struct OrbOptions {
  int num_features = 2000;
  int num_levels = 8;
  double scale_factor = 1.2;
  // Pyramid levels left out at the bottom (octaves 0 .. first_level-1): a wide image is
  // searched from a reduced copy on, as a 640-960 px image is, and its keypoints keep the
  // octave, and so the pixel sigma, of where they were found. -1: by resolution
  // (FirstLevelFor).
  int first_level = -1;
  int fast_threshold = 20;
  int fast_min_threshold = 7;
  int cell_px = 30;        // FAST grid cell size at each level
  int edge_threshold = 19;  // keypoints keep this far from the level's border
  int patch_radius = 15;    // orientation and descriptor patch (31 px across)
  int num_threads = 2;      // pyramid levels processed in parallel; same output for any count

  void Validate() const;  // throws ConfigError
  // The first level for images `width` px wide: first_level when given, else the fewest
  // levels that bring the width to kWidestFirstLevel px or less (0 up to that width).
  int FirstLevelFor(int width) const;
  static constexpr int kWidestFirstLevel = 960;
};

struct OrbKeypoint {
  Eigen::Vector2d pixel;  // level-0 pixel coordinates, OpenCV convention
  float angle_rad = 0.0f;
  int octave = 0;
  float response = 0.0f;
  float scale = 1.0f;  // scale_factor^octave
};

struct OrbFeatures {
  std::vector<OrbKeypoint> keypoints;
  std::vector<OrbDescriptor> descriptors;
  // Unit bearing vectors through the camera model (empty without a camera; an entry is
  // zero when the pixel is outside the model's domain).
  std::vector<Eigen::Vector3d> bearings;
};

class OrbExtractor {
 public:
  explicit OrbExtractor(const OrbOptions& options = {});
  // `mask`: optional, same size as `gray`, non-zero = usable. `camera`: optional.
  OrbFeatures Extract(const Image& gray, const Image* mask = nullptr, const Camera* camera = nullptr) const;
  const OrbOptions& options() const { return options_; }

 private:
  OrbOptions options_;
  std::vector<std::array<int8_t, 4>> pattern_;  // 256 point pairs (x1, y1, x2, y2)
  // The pattern steered to each of 30 orientations (12 degree steps, as in the ORB paper):
  // per orientation, 256 pairs of (dx, dy) offsets.
  std::vector<std::array<std::array<int8_t, 4>, 256>> steered_;
  std::vector<int> disc_half_width_;  // per row of the orientation disc
};

// A mask that excludes each quadrilateral's convex hull padded by `padding_px` (default
// rule: max(8 px, 0.012 of the image diagonal)); 255 = usable.
Image MakeExclusionMask(int width, int height, const std::vector<std::array<Eigen::Vector2d, 4>>& regions,
                        double padding_px = -1.0);

}  // namespace monotag
