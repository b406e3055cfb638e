// Atlas save and load end to end: desk_loop's final Atlas saved, desk_loop_revisit (the same
// scene along another path) localised in it from its first frame and scored in the saved
// world through the first run's own alignment; damaged or foreign Atlas files exit 3 before
// anything is written.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "e2e_support.h"
#include "monotag/core/atlas_file.h"
#include "monotag/core/errors.h"
#include "monotag/core/hash.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;
using e2e::Monotag;
using e2e::MonotagOutput;

fs::path Temp(const std::string& name) { return e2e::TempPath("monotag_atlas_", name); }

fs::path Scenario(const std::string& scenario) {
  const fs::path rec = Temp(scenario);
  e2e::MakeSharedFixture(rec / "recording.json", [&] {
    EXPECT_EQ(Monotag("synth --scenario " + scenario + " --fps 15 --out " + rec.string() + " --force"), 0);
  });
  return rec;
}

// desk_loop at 15 Hz with --atlas-out: the Atlas file and the first run's eval report.
struct SavedDeskLoop {
  fs::path atlas = Temp("desk_loop.atlas");
  fs::path report = Temp("first_report.json");
  SavedDeskLoop() {
    e2e::MakeSharedFixture(report, [&] {
      const fs::path rec = Scenario("desk_loop"), out = Temp("first_out");
      EXPECT_EQ(Monotag("run " + rec.string() + " --out " + out.string() + " --atlas-out " + atlas.string() + " --force"),
                0);
      EXPECT_EQ(Monotag("eval --est " + out.string() + " --ref " + (rec / "gt" / "camera.tum").string() + " --json " +
                        report.string() + " --force"),
                0);
    });
  }
};

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST(AtlasRun, ARevisitLocalisesInTheSavedWorldFromItsFirstFrame) {
  const SavedDeskLoop saved;
  const fs::path rec = Scenario("desk_loop_revisit"), out = Temp("revisit_out"), report = Temp("revisit_report.json");
  ASSERT_EQ(Monotag("run " + rec.string() + " --atlas-in " + saved.atlas.string() + " --out " + out.string() +
                    " --force"),
            0);
  // Scored through desk_loop's alignment, not refitted: the revisit's poses are in the saved world.
  ASSERT_EQ(Monotag("eval --est " + out.string() + " --ref " + (rec / "gt" / "camera.tum").string() +
                    " --align-with " + saved.report.string() + " --json " + report.string() + " --force"),
            0);
  const nlohmann::json primary = e2e::ReadJson(report)["primary"];
  EXPECT_EQ(primary["align"], "given");
  EXPECT_EQ(primary["map_id"], "map_0") << "the revisit lives in the saved map";
  EXPECT_GE(primary["coverage"].get<double>(), 0.9);
  EXPECT_LE(primary["ate_rmse_m"].get<double>(), 0.01);

  const nlohmann::json summary = e2e::ReadJson(out / "summary.json");
  EXPECT_EQ(summary["atlas"]["loaded_maps"], 1);
  EXPECT_EQ(summary["atlas"]["loaded"]["path"], saved.atlas.string());
  EXPECT_GE(summary["atlas"]["loaded"]["registered_anchors"].get<int>(), 1);
  const auto records = e2e::ReadJsonLines(out / "frames.jsonl");
  ASSERT_FALSE(records.empty());
  EXPECT_TRUE(records[0]["camera"]["valid"].get<bool>()) << "the first frame sees the saved anchors";
  EXPECT_EQ(records[0]["camera"]["map_id"], "map_0");
  const auto events = e2e::ReadJsonLines(out / "events.jsonl");
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events[0]["type"], "atlas_loaded");
  for (const auto& e : events) EXPECT_NE(e["type"], "initialization") << "no new map where the saved one is seen";
}

TEST(AtlasRun, DamagedOrForeignAtlasFilesExitWith3AndWriteNothing) {
  const SavedDeskLoop saved;
  const fs::path rec = Scenario("desk_loop_revisit");
  const std::string bytes = ReadBytes(saved.atlas);
  ASSERT_GT(bytes.size(), 1000u);
  const auto refused = [&](const std::string& name, const std::string& content, const std::string& words,
                           const std::string& extra = "") {
    const fs::path file = Temp(name), out = Temp(name + "_out");
    WriteBytes(file, content);
    fs::remove_all(out);
    std::string printed;
    EXPECT_EQ(MonotagOutput("run " + rec.string() + " --atlas-in " + file.string() + " --out " + out.string() + extra,
                            &printed),
              3)
        << name << ": " << printed;
    EXPECT_NE(printed.find(words), std::string::npos) << name << ": " << printed;
    EXPECT_FALSE(fs::exists(out)) << name;
  };
  refused("truncated.atlas", bytes.substr(0, bytes.size() / 2), "truncated");
  std::string flipped = bytes;
  flipped[bytes.size() / 3] ^= 0x10;
  refused("flipped.atlas", flipped, "corrupted");
  refused("text.atlas", "not an atlas\n", "not a MonoTag Atlas file");
  std::string versioned = bytes;
  versioned[8] = 2;
  refused("version.atlas", versioned, "format version 2");
  // The same recording with another focal length.
  const fs::path calib = Temp("other_camera.yaml");
  std::string yaml = ReadBytes(rec / "camera.yaml");
  const size_t data = yaml.find("data: [");
  ASSERT_NE(data, std::string::npos) << yaml;
  yaml.insert(data + 8, "1");  // "[ 4.57e+02" -> "[ 14.57e+02": fx 457 -> 1457
  WriteBytes(calib, yaml);
  refused("calibration.atlas", bytes, "another calibration", " --calib " + calib.string());
  // Mode markers has no ORB map to load into.
  EXPECT_EQ(Monotag("run " + rec.string() + " --mode markers --atlas-in " + saved.atlas.string() + " --out " +
                    Temp("markers_out").string() + " --force"),
            2);
}

TEST(AtlasRun, AnExistingAtlasIsReplacedOnlyWithForce) {
  const SavedDeskLoop saved;
  const fs::path rec = Scenario("desk_loop_revisit"), atlas = Temp("kept.atlas"), out = Temp("kept_out");
  WriteBytes(atlas, "the user's file");
  fs::remove_all(out);
  EXPECT_EQ(Monotag("run " + rec.string() + " --frames 0:20 --out " + out.string() + " --atlas-out " + atlas.string()), 3);
  EXPECT_EQ(ReadBytes(atlas), "the user's file");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(Monotag("run " + rec.string() + " --frames 0:20 --out " + out.string() + " --atlas-out " +
                    (out / "inside.atlas").string()),
            3)
      << "an Atlas inside the output folder would go with it";
}

// The reader on a real Atlas: a truncation at every 1 % of the file and random byte flips
// (with the checksum made to match, so the decoder's own checks meet them) give an IoError
// or a consistent Atlas, never a crash.
TEST(AtlasRun, TheReaderSurvivesTruncationAndFlipsOfARealFile) {
  const SavedDeskLoop saved;
  const std::string bytes = ReadBytes(saved.atlas);
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_NO_THROW(DecodeAtlas(bytes, "real"));
  for (int percent = 0; percent < 100; ++percent)
    EXPECT_THROW(DecodeAtlas(bytes.substr(0, bytes.size() * percent / 100), "real"), IoError) << percent << " %";
  std::mt19937 rng(5);
  int refused = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::string damaged = bytes;
    damaged[32 + rng() % (bytes.size() - 32)] ^= static_cast<char>(1 + rng() % 255);
    EXPECT_THROW(DecodeAtlas(damaged, "real"), IoError);
    Fnv1aHash hash;
    hash.Add(damaged.data() + 32, damaged.size() - 32);
    const uint64_t checksum = hash.value();
    std::memcpy(&damaged[24], &checksum, 8);
    try {
      DecodeAtlas(damaged, "real");
    } catch (const IoError&) {
      ++refused;
    }
  }
  // Most flips land in descriptors or pixel values a decoder cannot tell from real ones;
  // what it can tell (ids, counts, flags, finite values, unit vectors) it refuses.
  EXPECT_GT(refused, 0);
}

}  // namespace
}  // namespace monotag
