// Declared marker sides that the images contradict (issue: one of two anchors declared
// 0.096 m instead of 0.048 m bent the map to 22 mm ATE and 19.6 degrees, silently): the
// contradicted marker is left out, named in a warning, an event, the summary and the
// marker map, and the trajectory keeps the scale of the markers that agree.
#include <gtest/gtest.h>

#include "e2e_support.h"
#include "monotag/core/trajectory.h"
#include "monotag/eval/evaluate.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::MonotagOutput;
using e2e::ReadJson;
using e2e::ReadJsonLines;

const std::string kData = MONOTAG_DATA_DIR;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_sides_", name); }

// desk_loop's 60 first frames, and its markers.json with anchor 1 declared twice its size.
struct WrongSide {
  fs::path recording = Temp("rec");
  fs::path markers = Temp("doubled.json");
  WrongSide() {
    e2e::MakeSharedFixture(markers, [&] {
      EXPECT_EQ(e2e::Monotag("synth --scenario desk_loop --frames 60 --out " + recording.string() + " --force"), 0);
      nlohmann::json config = ReadJson(recording / "markers.json");
      for (auto& anchor : config["anchors"]) {
        if (anchor["ids"][0] == 1) anchor["side_m"] = 0.096;
      }
      WriteFileAtomically(markers.string(), config.dump());
    });
  }
};

void ExpectTheDoubledAnchorIsLeftOut(const std::string& mode) {
  const WrongSide input;
  const fs::path out = Temp("out_" + mode);
  std::string printed;
  ASSERT_EQ(MonotagOutput("run " + input.recording.string() + " --mode " + mode + " --markers " +
                              input.markers.string() + " --out " + out.string() + " --force",
                          &printed),
            0);
  EXPECT_NE(printed.find("marker 1: declared side 0.096 m, but its views agree at 0.04"), std::string::npos) << printed;
  int events = 0;
  for (const nlohmann::json& e : ReadJsonLines(out / "events.jsonl")) events += e["type"] == "anchor_side_contradicted";
  EXPECT_EQ(events, 1);
  const nlohmann::json summary = ReadJson(out / "summary.json");
  const nlohmann::json& contradicted = summary["maps"][0]["side_contradicted_anchors"];
  ASSERT_EQ(contradicted.size(), 1u) << summary.dump(2);
  EXPECT_EQ(contradicted[0]["id"], 1);
  EXPECT_NEAR(contradicted[0]["measured_side_m"].get<double>(), 0.048, 0.048 * 0.03);
  bool listed = false;
  const nlohmann::json marker_map = ReadJson(out / "marker_map.json");
  for (const nlohmann::json& m : marker_map["maps"][0]["markers"])
    listed = listed || (m["id"] == 1 && m["state"] == "side_contradicted");
  EXPECT_TRUE(listed);
  const eval::EvalReport report = eval::Evaluate(
      eval::ReadEstimate(out.string()), ReadTumTrajectory((input.recording / "gt" / "camera.tum").string()), {});
  EXPECT_EQ(report.maps[0].frames, 60);
  EXPECT_LT(report.maps[0].ate_rmse_m, 0.004);  // 0.7 mm with the right file; 22-97 mm when it bent the map
  EXPECT_LT(report.maps[0].rot_rmse_deg, 1.0);
}

TEST(DeclaredSides, AContradictedAnchorIsLeftOutOfTheMarkerLayout) { ExpectTheDoubledAnchorIsLeftOut("markers"); }

TEST(DeclaredSides, AContradictedAnchorIsNeverRegisteredInTheMap) { ExpectTheDoubledAnchorIsLeftOut("full"); }

// Real imagery: one of the six markers of the aruco_single video declared 30 % too large is
// found (its measured side within 2 % of the printed 50 mm); the right file finds nothing.
TEST(DeclaredSides, RealVideoFindsAThirtyPercentError) {
  const std::string video = kData + "/aruco_single/video.avi", calib = kData + "/aruco_single/intrinsics.yml";
  const fs::path wrong = Temp("aruco_wrong.json");
  WriteFileAtomically(wrong.string(), R"({"schema": "monotag.markers/1", "dictionary": "DICT_ARUCO_ORIGINAL",
    "anchors": [{"ids": [101, 701, 801, 901, 1001], "side_m": 0.05}, {"ids": [601], "side_m": 0.065}]})");
  std::string printed;
  const fs::path out = Temp("aruco_out");
  ASSERT_EQ(MonotagOutput("run " + video + " --calib " + calib + " --markers " + wrong.string() +
                              " --mode markers --out " + out.string() + " --force",
                          &printed),
            0);
  const nlohmann::json contradicted = ReadJson(out / "summary.json")["maps"][0]["side_contradicted_anchors"];
  ASSERT_EQ(contradicted.size(), 1u);
  EXPECT_EQ(contradicted[0]["id"], 601);
  EXPECT_NEAR(contradicted[0]["measured_side_m"].get<double>(), 0.05, 0.001);
  ASSERT_EQ(MonotagOutput("run " + video + " --calib " + calib + " --markers " + kData +
                              "/aruco_single/markers.json --mode markers --out " + out.string() + " --force",
                          &printed),
            0);
  EXPECT_TRUE(ReadJson(out / "summary.json")["maps"][0]["side_contradicted_anchors"].empty());
  EXPECT_EQ(printed.find("declared side"), std::string::npos) << printed;
}

}  // namespace
}  // namespace monotag
