#include <gtest/gtest.h>

#include <algorithm>

#include "monotag/core/angles.h"
#include "monotag/plugins/detector_registry.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"
#include "marker_only/rigid_group_pose.h"

namespace monotag {
namespace {


// A moving wrist constellation: joint PnP over its markers and known layout against the
// renderer's camera_from_body.
TEST(RigidGroupPose, ConstellationPoseMatchesGroundTruth) {
  const synth::Scene scene = synth::MakeScenario("wrist_dynamic", 1);
  const synth::ConstellationSpec& body = scene.constellations[0];
  std::map<int, Rigid3d> layout;
  for (const auto& m : body.markers) layout[m.id] = m.parent_from_marker;
  const synth::Renderer renderer(scene, 2);
  auto detector = CreateMarkerDetector("aruco", nlohmann::json::object());
  std::vector<double> position_errors, rotation_errors;
  int frames_with_two = 0, valid = 0;
  for (int frame = 0; frame < scene.frames; frame += 6) {
    const Image image = renderer.Render(frame);
    std::vector<AdmittedMarker> admitted;
    for (const MarkerDetection& d : detector->Detect(image))
      if (layout.count(d.id)) admitted.push_back(AdmitMarker(d, 0.03, renderer.camera(), image, {}));
    std::vector<const AdmittedMarker*> pointers;
    for (const auto& m : admitted) pointers.push_back(&m);
    const int accepted = static_cast<int>(std::count_if(admitted.begin(), admitted.end(), [](const auto& m) { return m.accepted; }));
    if (accepted < 2) continue;
    ++frames_with_two;
    const GroupPose pose = EstimateGroupPose(renderer.camera(), pointers, layout, {});
    if (!pose.valid) continue;
    ++valid;
    const synth::FrameTruth truth = renderer.Truth(frame);
    const Rigid3d camera_from_body = truth.world_from_camera.Inverse() * truth.world_from_body[0];
    position_errors.push_back((pose.camera_from_group.translation - camera_from_body.translation).norm());
    rotation_errors.push_back(RotationAngleBetween(pose.camera_from_group.rotation, camera_from_body.rotation) * kRadToDeg);
  }
  ASSERT_GE(frames_with_two, 10);
  std::sort(position_errors.begin(), position_errors.end());
  std::sort(rotation_errors.begin(), rotation_errors.end());
  std::printf("constellation: %d/%d frames valid, median error %.2f mm / %.3f deg, max %.2f mm\n", valid,
              frames_with_two, 1000 * position_errors[position_errors.size() / 2],
              rotation_errors[rotation_errors.size() / 2], 1000 * position_errors.back());
  EXPECT_GE(valid, 0.9 * frames_with_two);
  EXPECT_LE(position_errors[position_errors.size() / 2], 0.003);
  EXPECT_LE(rotation_errors[rotation_errors.size() / 2], 1.0);
}

// Exact corners of a 2-marker group seen by a pinhole camera.
struct Fixture {
  Camera camera{CameraModelType::kPinhole, 640, 480, {500, 500, 319.5, 239.5}};
  std::map<int, Rigid3d> layout = {{1, Rigid3d()},
                                   {2, Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.15, 0.0, 0.0))}};
  Rigid3d camera_from_group{Eigen::Quaterniond(Eigen::AngleAxisd(2.8, Eigen::Vector3d::UnitX())),
                            Eigen::Vector3d(-0.05, 0.02, 0.6)};

  AdmittedMarker Marker(int id, bool accepted, MarkerAmbiguity ambiguity) const {
    AdmittedMarker m;
    m.detection.id = id;
    m.side_m = 0.05;
    const Rigid3d truth = camera_from_group * layout.at(id);
    const double h = 0.025;
    const Eigen::Vector3d corners[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
    for (int k = 0; k < 4; ++k) m.detection.corners_px[k] = *camera.Project(truth * corners[k]);
    m.hypotheses.push_back({truth, 0.0});
    // A wrong branch: tilted by 20 degrees about the marker's x axis.
    m.hypotheses.push_back({truth * Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitX())),
                                            Eigen::Vector3d::Zero()),
                            0.1});
    m.accepted = accepted;
    m.ambiguity = accepted ? ambiguity : MarkerAmbiguity::kAssistOnly;
    m.reason = accepted ? "ok" : "contrast";
    return m;
  }
};

TEST(RigidGroupPose, AssistOnlyEvidenceNeverInitialisesAlone) {
  const Fixture f;
  const AdmittedMarker unresolved = f.Marker(1, true, MarkerAmbiguity::kUnresolved);
  const AdmittedMarker assist = f.Marker(2, false, MarkerAmbiguity::kAssistOnly);
  const GroupPose alone = EstimateGroupPose(f.camera, {&unresolved, &assist}, f.layout, {});
  EXPECT_FALSE(alone.valid);
  EXPECT_EQ(alone.reason, "single_unresolved");
  const GroupPose only_assist = EstimateGroupPose(f.camera, {&assist}, f.layout, {});
  EXPECT_FALSE(only_assist.valid);
  EXPECT_EQ(only_assist.reason, "no_admitted_marker");
}

TEST(RigidGroupPose, LayoutResolvesBranchesAndAssistsAreWeightedApart) {
  const Fixture f;
  const AdmittedMarker a = f.Marker(1, true, MarkerAmbiguity::kUnresolved);
  const AdmittedMarker b = f.Marker(2, true, MarkerAmbiguity::kUnresolved);
  const GroupPose pose = EstimateGroupPose(f.camera, {&a, &b}, f.layout, {});
  ASSERT_TRUE(pose.valid) << pose.reason;
  EXPECT_EQ(pose.marker_ids, (std::vector<int>{1, 2}));
  EXPECT_LT((pose.camera_from_group.translation - f.camera_from_group.translation).norm(), 1e-6);
  EXPECT_LT(pose.rms_px, 1e-6);

  const AdmittedMarker resolved = f.Marker(1, true, MarkerAmbiguity::kResolved);
  const AdmittedMarker assist = f.Marker(2, false, MarkerAmbiguity::kAssistOnly);
  const GroupPose with_assist = EstimateGroupPose(f.camera, {&resolved, &assist}, f.layout, {});
  ASSERT_TRUE(with_assist.valid);
  EXPECT_EQ(with_assist.marker_ids, (std::vector<int>{1}));
  EXPECT_EQ(with_assist.assist_ids, (std::vector<int>{2}));
}

}  // namespace
}  // namespace monotag
