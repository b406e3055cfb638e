#pragma once
// One frame of `monotag replay`: a run's record drawn over the input image (docs/outputs.md).

#include <nlohmann/json_fwd.hpp>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/rigid3.h"

namespace cv {
class Mat;
}

namespace monotag::cli {

struct ReplayAnchor {
  int id = -1;
  double side_m = 0.0;
  Rigid3d world_from_marker;
};

// Draws on `canvas` (BGR, the input image): the pose's ORB keypoints, each marker of the
// record outlined by its state with its id (and reason when rejected), the axes of
// `anchors` (the registered anchors of the frame's map) and of each measured wrist, and a
// banner with frame, time, validity, source, map and metric state.
void DrawReplayFrame(const nlohmann::json& record, const std::vector<Eigen::Vector2f>& keypoints,
                     const std::vector<ReplayAnchor>& anchors, const Camera& camera, cv::Mat* canvas);

}  // namespace monotag::cli
