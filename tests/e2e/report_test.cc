// `monotag report`: one HTML page that opens offline (every image embedded, nothing
// fetched), plots as PNG and SVG, the evaluation against the recording's own ground truth
// when it has one, and none without.
#include <gtest/gtest.h>

#include "e2e_support.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_report_", name); }

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(Report, ASelfContainedPageWithPlotsAndTheEvaluation) {
  const fs::path rec = Temp("rec"), out = Temp("run"), report = Temp("report");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 60 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force"), 0);
  ASSERT_EQ(Monotag("report " + out.string() + " --out " + report.string() + " --force"), 0);
  const std::string page = ReadTextFile((report / "report.html").string());
  EXPECT_EQ(Count(page, "src=\"data:image/png;base64,"), 4u) << "top, side, ATE, coverage";
  EXPECT_EQ(Count(page, "src=\"http"), 0u);
  EXPECT_EQ(Count(page, "<link"), 0u);
  for (const char* plot : {"trajectory_top", "trajectory_side", "ate", "coverage"}) {
    EXPECT_TRUE(fs::exists(report / (std::string(plot) + ".png"))) << plot;
    EXPECT_NE(ReadTextFile((report / (std::string(plot) + ".svg")).string()).find("<svg"), std::string::npos) << plot;
  }
  // The evaluation is the project's own: the same numbers as `monotag eval`.
  const fs::path direct = Temp("eval.json");
  ASSERT_EQ(Monotag("eval --est " + out.string() + " --ref " + (rec / "gt" / "camera.tum").string() + " --json " +
                    direct.string() + " --force"),
            0);
  EXPECT_EQ(e2e::ReadJson(report / "eval.json")["primary"], e2e::ReadJson(direct)["primary"]);
  EXPECT_NE(page.find("Against the reference"), std::string::npos);
  EXPECT_EQ(page.find("By provenance"), std::string::npos) << "every pose live: no split";
  EXPECT_EQ(Monotag("report " + out.string() + " --out " + report.string()), 3) << "replaced only with --force";
  EXPECT_EQ(Monotag("report " + rec.string() + " --out " + Temp("not_a_run").string()), 3);
}

// A map made metric after its start holds poses of more than one kind: the page splits its
// error by them, with the numbers of `monotag eval`.
TEST(Report, AMapOfSeveralKindsOfPosesHasItsErrorSplitByThem) {
  const fs::path rec = Temp("split_rec"), out = Temp("split_run"), report = Temp("split_report");
  ASSERT_EQ(Monotag("synth --scenario desk_loop --frames 60 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --force --set metric.seed_min_side_px=1e9"), 0);
  ASSERT_EQ(Monotag("report " + out.string() + " --out " + report.string() + " --force"), 0);
  const nlohmann::json kinds = e2e::ReadJson(report / "eval.json")["primary"]["by_provenance"];
  ASSERT_GE(kinds.size(), 2u);
  EXPECT_EQ(kinds[0]["provenance"], "live");
  EXPECT_EQ(kinds[1]["provenance"], "metric-later");
  const std::string page = ReadTextFile((report / "report.html").string());
  EXPECT_NE(page.find("By provenance"), std::string::npos);
  for (const auto& kind : kinds)
    EXPECT_NE(page.find("<td>" + kind["provenance"].get<std::string>() + "</td><td>" +
                        std::to_string(kind["frames"].get<int>()) + "</td>"),
              std::string::npos)
        << kind.dump();
}

TEST(Report, WithoutAReferenceThereIsNoErrorPlot) {
  const std::string aruco = std::string(MONOTAG_DATA_DIR) + "/aruco_single";
  const fs::path out = Temp("aruco_run"), report = Temp("aruco_report");
  ASSERT_EQ(Monotag("run " + aruco + "/video.avi --calib " + aruco + "/intrinsics.yml --markers " + aruco +
                    "/markers.json --out " + out.string() + " --force"),
            0);
  ASSERT_EQ(Monotag("report " + out.string() + " --out " + report.string() + " --force"), 0);
  EXPECT_FALSE(fs::exists(report / "ate.png"));
  EXPECT_FALSE(fs::exists(report / "eval.json"));
  EXPECT_EQ(Count(ReadTextFile((report / "report.html").string()), "data:image/png;base64,"), 3u);
}

}  // namespace
}  // namespace monotag
