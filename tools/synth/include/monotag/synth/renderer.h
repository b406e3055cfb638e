#pragma once
// Ray-casting renderer for synthetic recordings with exact ground truth.
// Every pixel is cast through the camera model (so distortion is exact, not warped
// afterwards). Pixels whose four corners see the same surface cell are box-filtered from
// the corner samples; pixels on any edge are supersampled S x S, which is what makes the
// 50 % crossing of a marker edge land on the true edge.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/image.h"
#include "monotag/core/rigid3.h"
#include "monotag/core/time.h"
#include "monotag/synth/scene.h"

namespace monotag::synth {

struct FrameTruth {
  int index = 0;
  TimestampNs timestamp_ns = 0;
  Rigid3d world_from_camera;
  std::vector<Rigid3d> world_from_body;  // one per constellation, scene order
};

// A marker's ground truth in world coordinates at one frame.
struct MarkerTruth {
  int id = 0;
  double side_m = 0.0;
  int constellation = -1;  // -1 for static anchors
  Rigid3d world_from_marker;
  std::vector<Eigen::Vector3d> corners_world_m;  // canonical order
};

struct ProbeHit {
  int primitive = -1;  // index of the hit rectangle, -1 for none
  int marker_id = -1;  // the marker hit, -1 when the rectangle is not a marker
  double depth_m = 0.0;
};

class Renderer {
 public:
  explicit Renderer(const Scene& scene, int num_threads = 2);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const Camera& camera() const;
  int num_frames() const;
  FrameTruth Truth(int frame) const;
  std::vector<MarkerTruth> Markers(int frame) const;

  // Deterministic for a given scene and frame, whatever the thread count.
  Image Render(int frame) const;
  // What the ray through `pixel` hits at `frame` (no supersampling): used by tests to
  // know which marker edges are unoccluded.
  ProbeHit Probe(int frame, const Eigen::Vector2d& pixel) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace monotag::synth
