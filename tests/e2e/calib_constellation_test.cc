// `monotag calib constellation`: the wrist fixture turned in front of a fixed camera gives
// its layout to a fraction of a millimetre; the layout then carries the wrist in a run; a
// recording whose views never connect the markers is refused with the groups named.
#include <gtest/gtest.h>

#include "e2e_support.h"
#include "monotag/core/angles.h"
#include "monotag/core/json_geometry.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;
using e2e::MonotagOutput;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_calib_constellation_", name); }

std::map<int, Rigid3d> Layout(const fs::path& path) {
  std::map<int, Rigid3d> layout;
  const nlohmann::json file = e2e::ReadJson(path);  // kept: the loop reads into it
  for (const auto& m : file["markers"]) layout[m["id"].get<int>()] = PoseFromJson(m["body_from_marker"], path.string());
  return layout;
}

TEST(CalibConstellation, TheTurnedFixtureGivesItsLayout) {
  const fs::path rec = Temp("fixture"), out = Temp("right.json"), report = Temp("report.json");
  ASSERT_EQ(Monotag("synth --scenario wrist_fixture --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("calib constellation " + rec.string() + " --ids 20-24 --side-m 0.03 --name right --origin 20 --out " +
                    out.string() + " --json " + report.string() + " --force"),
            0);
  const std::map<int, Rigid3d> truth = Layout(rec / "constellations" / "right.json");
  const std::map<int, Rigid3d> found = Layout(out);
  ASSERT_EQ(found.size(), 5u);
  // The body frame is marker 20's: compare marker 20 -> marker i.
  for (const auto& [id, pose] : found) {
    const Rigid3d expected = truth.at(20).Inverse() * truth.at(id);
    EXPECT_LT((pose.translation - expected.translation).norm(), 0.0005) << "marker " << id;
    EXPECT_LT(RotationAngleBetween(pose.rotation, expected.rotation) * kRadToDeg, 0.5) << "marker " << id;
  }
  const nlohmann::json r = e2e::ReadJson(report);
  EXPECT_EQ(r["origin_marker"], 20);
  EXPECT_EQ(r["markers"].size(), 5u);
  for (const auto& m : r["markers"]) {
    EXPECT_GE(m["views"].get<int>(), 10) << m.dump();
    EXPECT_LT(m["rms_px"].get<double>(), 0.5) << m.dump();
  }
  EXPECT_FALSE(r["pair_views"].empty());
  EXPECT_EQ(Monotag("calib constellation " + rec.string() + " --ids 20-24 --side-m 0.03 --name right --out " + out.string()),
            3);  // exists, no --force

  // The layout found drives the wrist in a run of wrist_dynamic (same fixture).
  const fs::path dynamic = Temp("dynamic"), run = Temp("dynamic_out");
  ASSERT_EQ(Monotag("synth --scenario wrist_dynamic --frames 60 --out " + dynamic.string() + " --force"), 0);
  fs::copy_file(out, dynamic / "constellations" / "right.json", fs::copy_options::overwrite_existing);
  ASSERT_EQ(Monotag("run " + dynamic.string() + " --mode markers --out " + run.string() + " --force"), 0);
  EXPECT_GT(e2e::ReadJson(run / "summary.json")["wrists"]["right"]["frames_measured"].get<int>(), 10);
}

TEST(CalibConstellation, MarkersNeverSeenTogetherAreRefusedByGroup) {
  // wrist_static's camera looks down at the resting fixture: the side faces are seen
  // alone or with the top, never enough to connect them all.
  const fs::path rec = Temp("static"), out = Temp("left.json");
  ASSERT_EQ(Monotag("synth --scenario wrist_static --out " + rec.string() + " --force"), 0);
  std::string printed;
  EXPECT_EQ(MonotagOutput("calib constellation " + rec.string() + " --ids 10-14 --side-m 0.03 --name left --out " +
                              out.string() + " --force",
                          &printed),
            2);
  EXPECT_NE(printed.find("do not connect into one body: groups {"), std::string::npos) << printed;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(MonotagOutput("calib constellation " + rec.string() + " --ids 10-x --side-m 0.03 --name left --out " +
                              out.string(),
                          &printed),
            2);
  EXPECT_NE(printed.find("must look like 0-3,7"), std::string::npos) << printed;
}

}  // namespace
}  // namespace monotag
