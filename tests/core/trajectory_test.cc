#include <gtest/gtest.h>

#include <filesystem>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/core/trajectory.h"

namespace monotag {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("monotag_core_" + name)).string();
}

TEST(Trajectory, TumRoundTripKeepsNanoseconds) {
  Trajectory trajectory;
  trajectory.push_back({1403715274312143104, Rigid3d(Eigen::Quaterniond(0.5, 0.5, -0.5, 0.5),
                                                     Eigen::Vector3d(1, 2, 3))});
  trajectory.push_back({5, Rigid3d()});
  const std::string path = TempPath("roundtrip.tum");
  WriteTumTrajectory(path, trajectory);
  const Trajectory read = ReadTumTrajectory(path);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].timestamp_ns, 1403715274312143104);
  EXPECT_EQ(read[1].timestamp_ns, 5);
  EXPECT_LT((read[0].world_from_body.translation - Eigen::Vector3d(1, 2, 3)).norm(), 1e-9);
  EXPECT_LT(read[0].world_from_body.rotation.angularDistance(trajectory[0].world_from_body.rotation), 1e-8);
}

TEST(Trajectory, EurocCsvIsDetectedByContent) {
  const std::string path = TempPath("gt.csv");
  WriteFileAtomically(path,
                      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
                      "q_RS_y [], q_RS_z []\n1000,1,2,3,1,0,0,0\n2000,1,2,4,0,1,0,0\n");
  const Trajectory read = ReadTrajectory(path);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[1].timestamp_ns, 2000);
  EXPECT_NEAR(read[1].world_from_body.rotation.x(), 1.0, 1e-12);
}

TEST(Trajectory, MalformedLineNamesFileAndLine) {
  const std::string path = TempPath("bad.tum");
  WriteFileAtomically(path, "0.0 0 0 0 0 0 0 1\n0.1 0 0\n");
  try {
    ReadTumTrajectory(path);
    FAIL() << "expected an IoError";
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("line 2"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find(path), std::string::npos);
  }
}

std::string ReadError(const std::string& name, const std::string& content) {
  const std::string path = TempPath(name);
  WriteFileAtomically(path, content);
  try {
    ReadTrajectory(path);
  } catch (const IoError& error) {
    return error.what();
  }
  return "";
}

// A comma-separated TUM file used to be read as EuRoC with its columns shifted.
TEST(Trajectory, CommaSeparatedTumIsNotReadAsEuroc) {
  const std::string message = ReadError("comma.tum", "0.5,1,2,3,0,0,0,1\n");
  EXPECT_NE(message.find("not integer nanoseconds"), std::string::npos) << message;
}

TEST(Trajectory, EurocQuaternionsMustBeUnitNorm) {
  const std::string message = ReadError("notunit.csv", "1000,1,2,3,2,0,0,0\n");
  EXPECT_NE(message.find("not unit-norm"), std::string::npos) << message;
  EXPECT_NE(ReadError("short.csv", "1000,1,2,3\n").find("got 4 fields"), std::string::npos);
  EXPECT_NE(ReadError("word.csv", "1000,1,x,3,1,0,0,0\n").find("'x' is not a number"), std::string::npos);
}

TEST(Trajectory, TumQuaternionOfNanIsRefused) {
  // NaN compares false with everything: a plain "> tolerance" test would let it through.
  EXPECT_NE(ReadError("nan.tum", "0.0 0 0 0 0 0 0 nan\n").find("line 1"), std::string::npos);
}

}  // namespace
}  // namespace monotag
