// `monotag print`: markers, a ChArUco board and constellation faces as PDF and SVG,
// rasterised at 600 dpi (pdftoppm, rsvg-convert) and detected: every black square has the
// side asked for, within 0.05 mm.
#include <gtest/gtest.h>

#include <cmath>

#include "e2e_support.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;
using e2e::MonotagOutput;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_print_", name); }

// Rasterises a PDF or SVG at 600 dpi and returns each detected marker's four side lengths in mm.
std::map<int, std::vector<double>> PrintedSides(const fs::path& file, const std::string& dictionary) {
  const fs::path png = file.string() + ".png";
  const std::string command =
      file.extension() == ".pdf"
          ? "pdftoppm -r 600 -gray -png -singlefile " + file.string() + " " + file.string()
          : "rsvg-convert --dpi-x 600 --dpi-y 600 -b white -o " + png.string() + " " + file.string();
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  const fs::path json = file.string() + ".json";
  EXPECT_EQ(Monotag("detect " + png.string() + " --dictionary " + dictionary + " --json " + json.string() + " --force"), 0);
  std::map<int, std::vector<double>> sides;
  const nlohmann::json detections = e2e::ReadJson(json)["frames"][0]["detections"];
  for (const auto& d : detections) {
    const auto& c = d["corners_px"];
    for (int k = 0; k < 4; ++k) {
      const double dx = c[(k + 1) % 4][0].get<double>() - c[k][0].get<double>();
      const double dy = c[(k + 1) % 4][1].get<double>() - c[k][1].get<double>();
      sides[d["id"].get<int>()].push_back(std::hypot(dx, dy) * 25.4 / 600.0);
    }
  }
  return sides;
}

void ExpectSides(const std::map<int, std::vector<double>>& sides, size_t count, double side_mm, const std::string& what) {
  EXPECT_EQ(sides.size(), count) << what;
  for (const auto& [id, lengths] : sides)
    for (double length : lengths) EXPECT_NEAR(length, side_mm, 0.05) << what << " marker " << id;
}

TEST(Print, MarkersAreTheirSideOnPaperInPdfAndSvg) {
  for (const char* ext : {".pdf", ".svg"}) {
    const fs::path file = Temp(std::string("markers") + ext);
    ASSERT_EQ(Monotag("print markers --dictionary DICT_4X4_50 --ids 0-3 --side-mm 48 --out " + file.string() + " --force"), 0);
    ExpectSides(PrintedSides(file, "DICT_4X4_50"), 4, 48.0, ext);
  }
}

TEST(Print, ABoardAndAConstellationsFaces) {
  const fs::path board = Temp("board.pdf");
  ASSERT_EQ(Monotag("print board --board charuco --squares 5x7 --square-mm 30 --marker-mm 15 --dictionary DICT_6X6_250"
                    " --out " + board.string() + " --force"),
            0);
  ExpectSides(PrintedSides(board, "DICT_6X6_250"), 17, 15.0, "charuco board");  // 5x7 holds 17 markers

  const fs::path rec = Temp("wrist_rec"), faces = Temp("faces.svg");
  ASSERT_EQ(Monotag("synth --scenario wrist_dynamic --frames 1 --out " + rec.string() + " --force"), 0);
  ASSERT_EQ(Monotag("print constellation --layout " + (rec / "constellations" / "right.json").string() + " --out " +
                    faces.string() + " --force"),
            0);
  ExpectSides(PrintedSides(faces, "DICT_4X4_50"), 5, 30.0, "constellation faces");
}

TEST(Print, WhatCannotBePrintedIsRefused) {
  std::string printed;
  EXPECT_EQ(MonotagOutput("print markers --ids 0-3 --side-mm 48 --out " + Temp("m.png").string() + " --force", &printed), 2);
  EXPECT_NE(printed.find(".pdf or .svg"), std::string::npos) << printed;
  EXPECT_EQ(MonotagOutput("print markers --ids 0-49 --side-mm 48 --out " + Temp("many.svg").string() + " --force", &printed),
            2);
  EXPECT_NE(printed.find("more than one page"), std::string::npos) << printed;
  EXPECT_EQ(Monotag("print markers --ids 0-49 --side-mm 48 --out " + Temp("many.pdf").string() + " --force"), 0);
  EXPECT_EQ(MonotagOutput("print board --squares 5x7 --square-mm 40 --out " + Temp("big.pdf").string() + " --force", &printed),
            2);
  EXPECT_NE(printed.find("does not fit"), std::string::npos) << printed;
  EXPECT_EQ(MonotagOutput("print markers --ids 0-60 --side-mm 48 --out " + Temp("m.pdf").string() + " --force", &printed), 2);
  EXPECT_NE(printed.find("not in DICT_4X4_50"), std::string::npos) << printed;
  const fs::path existing = Temp("existing.pdf");
  ASSERT_EQ(Monotag("print markers --ids 0 --side-mm 48 --out " + existing.string() + " --force"), 0);
  EXPECT_EQ(Monotag("print markers --ids 0 --side-mm 48 --out " + existing.string()), 3);
}

}  // namespace
}  // namespace monotag
