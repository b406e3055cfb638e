#pragma once
// Sub-pixel marker corners from the marker's outer edges: along each edge, the 50 %
// crossing between the black border and the white quiet zone is measured on many
// profiles, a line is fitted to them, and adjacent lines are intersected. On exact renders
// this removes the ~0.6 px inward bias of OpenCV's contour corners (benchmarks/RESULTS.md).
// Edges are treated as straight in the image: exact for pinhole cameras, an approximation
// under strong distortion.

#include <array>

#include <Eigen/Core>

#include "monotag/core/image.h"

namespace monotag {

struct EdgeFitOptions {
  int cells = 6;             // cells across the marker including its black border (4x4 -> 6)
  int iterations = 3;
  double min_cell_px = 1.5;  // smaller markers are left as they are
  int max_profiles_per_edge = 60;
  double crossing_step_px = 0.05;  // along each profile, where the 50 % crossing is sought
};

// Refines `corners` (canonical order, dark inside, light outside) in place. Returns false
// and leaves them unchanged when the marker is too small, near the border, or the fit moves
// a corner implausibly far (> max(3 px, one cell)).
bool RefineCornersByEdgeFit(const Image& gray, std::array<Eigen::Vector2d, 4>* corners,
                            const EdgeFitOptions& options = {});

}  // namespace monotag
