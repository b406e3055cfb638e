#include <gtest/gtest.h>

#include <filesystem>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/frontend/calibration_io.h"

namespace monotag {
namespace {
namespace fs = std::filesystem;

const std::string kData = MONOTAG_DATA_DIR;

std::string Temp(const std::string& name) {
  return (fs::temp_directory_path() / ("monotag_calib_" + name)).string();
}

TEST(CalibrationIo, ReadsOpenCvYaml) {
  const std::string path = kData + "/aruco_single/intrinsics.yml";
  const Camera camera = ReadCalibration(path);
  EXPECT_EQ(camera.model(), CameraModelType::kRadTan);
  EXPECT_EQ(camera.width(), 640);
  EXPECT_EQ(camera.height(), 480);
  EXPECT_DOUBLE_EQ(camera.fx(), 628.158);
  EXPECT_DOUBLE_EQ(camera.cy(), 260.908);
  EXPECT_DOUBLE_EQ(camera.params()[4], 0.0995485);
}

TEST(CalibrationIo, ReadsEurocSensorYaml) {
  const std::string path = kData + "/euroc_v101_micro/cam0/sensor.yaml";
  const Camera camera = ReadCalibration(path);
  EXPECT_EQ(camera.model(), CameraModelType::kRadTan);
  EXPECT_EQ(camera.width(), 752);
  EXPECT_DOUBLE_EQ(camera.fx(), 458.654);
  EXPECT_DOUBLE_EQ(camera.params()[7], 1.76187114e-05);
  EXPECT_DOUBLE_EQ(camera.params()[8], 0.0);
}

TEST(CalibrationIo, ReadsJsonAndWritesYamlThatReadsBack) {
  const std::string json = Temp("cam.json");
  WriteFileAtomically(json,
                      R"({"image_size":[1280,720],"camera_matrix":[[600,0,640],[0,601,360],[0,0,1]],)"
                      R"("dist_coeffs":[0.1,-0.01,0.002,-0.001],"model":"fisheye"})");
  const Camera camera = ReadCalibration(json);
  EXPECT_EQ(camera.model(), CameraModelType::kFisheye);
  EXPECT_DOUBLE_EQ(camera.fy(), 601.0);
  const std::string yaml = Temp("cam.yaml");
  WriteCalibrationYaml(yaml, camera);
  const Camera again = ReadCalibration(yaml);
  EXPECT_EQ(again.model(), camera.model());
  EXPECT_EQ(again.params(), camera.params());
  EXPECT_EQ(again.width(), 1280);
}

TEST(CalibrationIo, MissingFieldIsNamed) {
  const std::string yaml = Temp("missing.yaml");
  WriteFileAtomically(yaml, "%YAML:1.0\nimage_width: 640\nimage_height: 480\n");
  try {
    ReadCalibration(yaml);
    FAIL();
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("camera_matrix"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find(yaml), std::string::npos);
  }
  EXPECT_THROW(ReadCalibration(Temp("does_not_exist.yaml")), IoError);
  const std::string bad_model = Temp("bad_model.json");
  WriteFileAtomically(bad_model, R"({"image_size":[64,48],"camera_matrix":[1,0,1,0,1,1,0,0,1],"model":"omni"})");
  EXPECT_THROW(ReadCalibration(bad_model), ConfigError);
}

std::string CalibrationError(const std::string& name, const std::string& json) {
  const std::string path = Temp(name);
  WriteFileAtomically(path, json);
  try {
    ReadCalibration(path);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

// Skew and an unnormalised matrix used to be ignored: fx, fy, cx, cy were read as if the
// matrix were [fx 0 cx; 0 fy cy; 0 0 1].
TEST(CalibrationIo, SkewAndUnnormalisedMatricesAreRefused) {
  const std::string skew = CalibrationError("skew.json", R"({"image_size":[640,480],"camera_matrix":[500,3,320,0,500,240,0,0,1]})");
  EXPECT_NE(skew.find("skew"), std::string::npos) << skew;
  const std::string scaled = CalibrationError("k22.json", R"({"image_size":[640,480],"camera_matrix":[1000,0,640,0,1000,480,0,0,2]})");
  EXPECT_NE(scaled.find("expected [fx 0 cx; 0 fy cy; 0 0 1]"), std::string::npos) << scaled;
  const std::string yaml = Temp("skew.yaml");
  WriteFileAtomically(yaml, "%YAML:1.0\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n  rows: 3\n"
                            "  cols: 3\n  dt: d\n  data: [500, 0.5, 320, 0, 500, 240, 0, 0, 1]\n");
  EXPECT_THROW(ReadCalibration(yaml), ConfigError);
}

TEST(CalibrationIo, APrincipalPointOutsideTheImageIsRefused) {
  const std::string outside = CalibrationError("pp.json", R"({"image_size":[640,480],"camera_matrix":[500,0,3200,0,500,240,0,0,1]})");
  EXPECT_NE(outside.find("lies outside the 640x480 image"), std::string::npos) << outside;
  EXPECT_EQ(CalibrationError("pp_ok.json", R"({"image_size":[640,480],"camera_matrix":[500,0,330,0,500,230,0,0,1]})"), "");
}

}  // namespace
}  // namespace monotag
