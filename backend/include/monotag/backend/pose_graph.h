#pragma once
// The essential-graph optimisation after a loop: keyframe similarities (camera_from_world)
// linked by relative-similarity edges measured before the correction, plus the loop edges.
// Arbitrary-scale maps optimise Sim(3); metric maps hold every scale (SE(3) edges).

#include <string>
#include <vector>

#include "monotag/core/sim3.h"

namespace monotag {

struct PoseGraphEdge {
  int i = 0, j = 0;
  Sim3d i_from_j;
  double weight = 1.0;
  double log_scale_weight = 1.0;  // the relative scale's own information, on top of `weight`
};

struct PoseGraphOptions {
  bool fix_scale = false;  // metric maps
  int max_iterations = 30;
  double sigma_rotation = 1.0;
  double sigma_translation = 1.0;
  double sigma_log_scale = 1.0;
};

struct PoseGraphSummary {
  bool usable = false;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  std::string brief;
};

// `scale_held` (optional): nodes whose log scale stays at its initial value while rotation
// and translation move (re-anchoring holds the measured scale of a region).
PoseGraphSummary SolvePoseGraph(std::vector<Sim3d>* camera_from_world, const std::vector<bool>& fixed,
                                const std::vector<PoseGraphEdge>& edges, const PoseGraphOptions& options,
                                const std::vector<bool>* scale_held = nullptr);

}  // namespace monotag
