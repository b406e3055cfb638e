#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/trajectory.h"
#include "monotag/frontend/recording.h"
#include "monotag/synth/motion.h"
#include "monotag/synth/recording_writer.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"
#include "monotag/synth/scene_json.h"

namespace monotag::synth {
namespace {
namespace fs = std::filesystem;

TEST(Scenarios, AllBuiltInsAreValidAndRoundTripThroughJson) {
  for (const std::string& name : ScenarioNames()) {
    const Scene scene = MakeScenario(name, 5);
    EXPECT_NO_THROW(ValidateScene(scene)) << name;
    const nlohmann::json json = SceneToJson(scene);
    const Scene again = SceneFromJson(json);
    EXPECT_EQ(SceneToJson(again).dump(), json.dump()) << name;
  }
  EXPECT_THROW(MakeScenario("nope", 1), ConfigError);
}

TEST(Scenarios, UnknownKeysAndBadValuesAreNamed) {
  nlohmann::json json = SceneToJson(MakeScenario("desk_loop", 1));
  json["render"]["supersampel"] = 4;
  try {
    SceneFromJson(json);
    FAIL();
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("supersampel"), std::string::npos) << error.what();
  }
  json = SceneToJson(MakeScenario("desk_loop", 1));
  json["markers"][0]["side_m"] = -1.0;
  EXPECT_THROW(SceneFromJson(json), ConfigError);
  json = SceneToJson(MakeScenario("desk_loop", 1));
  json["markers"][1]["id"] = json["markers"][0]["id"];
  EXPECT_THROW(SceneFromJson(json), ConfigError);
}

// Head-like motion (docs/synthetic.md): no built-in path spins faster than a head turns.
TEST(Scenarios, CamerasTurnAtMostAtAHumanHeadRate) {
  for (const std::string& name : ScenarioNames()) {
    const Scene scene = MakeScenario(name, 1);
    const Renderer renderer(scene, 1);
    double fastest_deg_s = 0.0;
    for (int frame = 1; frame < scene.frames; ++frame) {
      const double angle = renderer.Truth(frame - 1).world_from_camera.rotation.angularDistance(
          renderer.Truth(frame).world_from_camera.rotation);
      fastest_deg_s = std::max(fastest_deg_s, angle * 180.0 / 3.14159265358979323846 * scene.fps);
    }
    EXPECT_LT(fastest_deg_s, 200.0) << name;
  }
}

TEST(Scenarios, TwoStationsAreNeverCoVisible) {
  const Scene scene = MakeScenario("two_stations", 1);
  const Renderer renderer(scene, 1);
  for (int frame = 0; frame < scene.frames; frame += 5) {
    const Rigid3d camera_from_world = renderer.Truth(frame).world_from_camera.Inverse();
    bool station_a = false, station_b = false;
    for (const MarkerTruth& m : renderer.Markers(frame)) {
      const auto pixel = renderer.camera().Project(camera_from_world * m.world_from_marker.translation);
      if (!pixel || !renderer.camera().IsInImage(*pixel)) continue;
      (m.id <= 1 ? station_a : station_b) = true;
    }
    EXPECT_FALSE(station_a && station_b) << "frame " << frame;
  }
}

TEST(Motion, SplinePassesThroughWaypointsAndRestsAtEnds) {
  const std::vector<double> times = {0.0, 1.0, 3.0};
  const std::vector<Eigen::Vector3d> points = {{0, 0, 0}, {1, 2, 0}, {2, 0, 1}};
  EXPECT_LT((InterpolateSpline(times, points, 1.0) - points[1]).norm(), 1e-12);
  EXPECT_LT((InterpolateSpline(times, points, 5.0) - points[2]).norm(), 1e-12);
  const Eigen::Vector3d near_start = InterpolateSpline(times, points, 1e-4);
  EXPECT_LT(near_start.norm(), 1e-6);  // zero velocity at the start
  const Rigid3d look = LookAt({0, 0, 1}, {0, 5, 1});
  EXPECT_LT((look.rotation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_LT((look.rotation * Eigen::Vector3d::UnitY() + Eigen::Vector3d::UnitZ()).norm(), 1e-12);  // y down
}

TEST(Renderer, SameBytesForAnyThreadCount) {
  Scene scene = MakeScenario("wrist_dynamic", 3);
  const Renderer one(scene, 1), two(scene, 2);
  for (int frame : {0, 50}) EXPECT_EQ(one.Render(frame).pixels, two.Render(frame).pixels);
  scene.render.motion_blur_samples = 3;
  scene.render.brightness_amplitude = 0.2;
  const Renderer blurred(scene, 2);
  EXPECT_NE(blurred.Render(50).pixels, two.Render(50).pixels);
}

// Motion blur samples before time 0 see the markers (they are covered only when a scene
// says so): frame 0 with three samples over a vanishing exposure is the unblurred frame.
TEST(Renderer, BlurSamplesBeforeTimeZeroSeeTheMarkers) {
  Scene scene = MakeScenario("desk_loop", 1);
  scene.render.noise_sigma = 0.0;
  const Image sharp = Renderer(scene, 1).Render(0);
  scene.render.motion_blur_samples = 3;
  scene.render.exposure_s = 1e-9;
  const Image blurred = Renderer(scene, 1).Render(0);
  int worst = 0;
  for (size_t i = 0; i < sharp.pixels.size(); ++i) worst = std::max(worst, std::abs(sharp.pixels[i] - blurred.pixels[i]));
  EXPECT_LE(worst, 1);
}

// Point lights: a wall lit from close by is brighter than the same wall lit from afar, and
// without lights the albedo is rendered as it is (gain `light`).
TEST(Renderer, PointLightsFallOffWithDistance) {
  Scene scene = MakeScenario("desk_loop", 1);
  scene.render.noise_sigma = 0.0;
  const auto mean_grey = [](const Image& image) {
    double sum = 0.0;
    for (uint8_t v : image.pixels) sum += v;
    return sum / image.pixels.size();
  };
  const double unlit = mean_grey(Renderer(scene, 1).Render(0));
  scene.render.ambient = 0.3;
  const Eigen::Vector3d eye = Renderer(scene, 1).Truth(0).world_from_camera.translation;
  scene.render.lights = {{eye + Eigen::Vector3d(0, 0, 0.3), 0.3}};
  const double near_light = mean_grey(Renderer(scene, 1).Render(0));
  scene.render.lights = {{eye + Eigen::Vector3d(0, 0, 3.0), 0.3}};
  const double far_light = mean_grey(Renderer(scene, 1).Render(0));
  EXPECT_GT(near_light, far_light + 10.0);
  EXPECT_LT(far_light, unlit);  // ambient 0.3 plus a weak far light is darker than 1.0
  nlohmann::json json = SceneToJson(scene);
  json["render"]["lights"][0]["intensity"] = -1.0;
  EXPECT_THROW(SceneFromJson(json), ConfigError);
  json = SceneToJson(MakeScenario("room_walk", 1));
  json["surfaces"][0]["emission"] = -0.5;
  EXPECT_THROW(SceneFromJson(json), ConfigError);
}

TEST(RecordingWriter, WritesAReadableDeterministicRecording) {
  const fs::path a = fs::temp_directory_path() / "monotag_synth_a";
  const fs::path b = fs::temp_directory_path() / "monotag_synth_b";
  fs::remove_all(a);
  fs::remove_all(b);
  Scene scene = MakeScenario("wrist_static", 4);
  scene.frames = 3;
  WriteOptions options;
  WriteSyntheticRecording(scene, a.string(), options);
  options.num_threads = 1;
  WriteSyntheticRecording(scene, b.string(), options);
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    const fs::path other = b / fs::relative(entry.path(), a);
    EXPECT_EQ(ReadTextFile(entry.path().string()), ReadTextFile(other.string())) << entry.path();
  }
  // Never overwritten without force; replaced with it.
  EXPECT_THROW(WriteSyntheticRecording(scene, a.string(), options), IoError);
  options.force = true;
  EXPECT_NO_THROW(WriteSyntheticRecording(scene, a.string(), options));

  Recording recording = OpenRecording(a.string(), {});
  ASSERT_TRUE(recording.camera.has_value());
  EXPECT_EQ(recording.camera->width(), 640);
  EXPECT_EQ(recording.frames->frame_count(), 3);
  EXPECT_FALSE(recording.markers_path.empty());
  EXPECT_TRUE(fs::exists(a / "gt" / "left.tum"));
  EXPECT_TRUE(fs::exists(a / "constellations" / "left.json"));
  EXPECT_EQ(ReadTumTrajectory((a / "gt" / "camera.tum").string()).size(), 3u);
  const auto gt = nlohmann::json::parse(ReadTextFile((a / "gt" / "markers.json").string()));
  EXPECT_EQ(gt["markers"].size(), 2u);
  EXPECT_EQ(gt["markers"][0]["corners_world_m"].size(), 4u);
}

}  // namespace
}  // namespace monotag::synth
