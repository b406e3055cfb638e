// Place recognition (tracker/place_recognition.h) on a rendered loop: frames of the first
// lap are indexed as keyframes; each query frame is scored against them with its time
// neighbours left out (as the tracker leaves out recent and covisible keyframes). Recall@k:
// a query that truly revisits an indexed place (camera within 0.5 m and 30 degrees of an
// indexed frame) finds one such frame among its k best scores. Also times Add and Scores.
// Usage: place_recognition_benchmark [--scenario room_loop] [--step 8] [--gap-s 3]

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>

#include "monotag/core/stopwatch.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"
#include "monotag/tracker/place_recognition.h"

namespace {


bool SamePlace(const monotag::Rigid3d& a, const monotag::Rigid3d& b) {
  const Eigen::Vector3d za = a.rotation * Eigen::Vector3d::UnitZ(), zb = b.rotation * Eigen::Vector3d::UnitZ();
  return (a.translation - b.translation).norm() < 0.5 && za.dot(zb) > std::cos(30.0 * 3.14159265358979 / 180.0);
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario = "room_loop";
  int step = 8;
  double gap_s = 3.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--scenario")) scenario = argv[i + 1];
    if (!std::strcmp(argv[i], "--step")) step = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--gap-s")) gap_s = std::atof(argv[i + 1]);
  }
  const monotag::synth::Scene scene = monotag::synth::MakeScenario(scenario, 1);
  const monotag::synth::Renderer renderer(scene, 2);
  const monotag::OrbExtractor extractor;
  std::vector<int> frames;
  std::vector<std::vector<monotag::OrbDescriptor>> descriptors;
  std::vector<monotag::Rigid3d> poses;
  for (int f = 0; f < renderer.num_frames(); f += step) {
    frames.push_back(f);
    descriptors.push_back(extractor.Extract(renderer.Render(f)).descriptors);
    poses.push_back(renderer.Truth(f).world_from_camera);
  }
  monotag::KeyFrameIndex index;
  const monotag::Stopwatch add_watch;
  for (size_t k = 0; k < frames.size(); ++k) index.Add(monotag::KeyFrameId(static_cast<int>(k)), descriptors[k]);
  const double add_ms = 1000 * add_watch.Seconds() / frames.size();
  const int gap = static_cast<int>(gap_s * scene.fps / step);
  int revisits = 0, recall1 = 0, recall3 = 0;
  double query_ms = 0.0;
  for (size_t q = 0; q < frames.size(); ++q) {
    const monotag::Stopwatch watch;
    const auto scores = index.Scores(descriptors[q]);
    query_ms += 1000 * watch.Seconds();
    std::vector<std::pair<double, int>> ranked;
    bool revisit = false;
    for (size_t k = 0; k < frames.size(); ++k) {
      if (std::abs(static_cast<int>(k) - static_cast<int>(q)) <= gap) continue;  // time neighbours
      revisit = revisit || SamePlace(poses[q], poses[k]);
      const auto it = scores.find(monotag::KeyFrameId(static_cast<int>(k)));
      ranked.push_back({it == scores.end() ? 0.0 : it->second, static_cast<int>(k)});
    }
    if (!revisit) continue;
    ++revisits;
    std::sort(ranked.rbegin(), ranked.rend());
    for (int r = 0; r < 3 && r < static_cast<int>(ranked.size()); ++r) {
      if (!SamePlace(poses[q], poses[ranked[r].second])) continue;
      recall1 += r == 0;
      ++recall3;
      break;
    }
  }
  std::printf("%s: %zu indexed frames (every %d), %d revisiting queries, recall@1 %.2f, recall@3 %.2f, "
              "add %.2f ms/keyframe, query %.2f ms\n",
              scenario.c_str(), frames.size(), step, revisits, revisits ? static_cast<double>(recall1) / revisits : 0.0,
              revisits ? static_cast<double>(recall3) / revisits : 0.0, add_ms, query_ms / frames.size());
  return 0;
}
