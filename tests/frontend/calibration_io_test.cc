#include <gtest/gtest.h>

#include <filesystem>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"
#include "monotag/frontend/calibration_io.h"
#include "monotag/frontend/kalibr_camchain.h"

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

namespace monotag {
namespace {

// A camchain as kalibr_calibrate_cameras writes it (two cameras; cam0 is read).
constexpr const char* kKalibrCamchain = R"(cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  distortion_model: radtan
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [0.9999, 0.0023, 0.0003, -0.1101]
  - [-0.0023, 0.9999, -0.0140, 0.0004]
  - [-0.0002, 0.0140, 0.9999, -0.0008]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_coeffs: [-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05]
  distortion_model: radtan
  intrinsics: [457.587, 456.134, 379.999, 255.238]
  resolution: [752, 480]
  rostopic: /cam1/image_raw
)";

TEST(KalibrCamchain, Cam0IsReadAndWrittenBack) {
  const std::string path = Temp("camchain.yaml");
  WriteFileAtomically(path, kKalibrCamchain);
  const Camera camera = ReadCalibration(path);
  EXPECT_EQ(camera.model(), CameraModelType::kRadTan);
  EXPECT_EQ(camera.width(), 752);
  EXPECT_EQ(camera.height(), 480);
  EXPECT_DOUBLE_EQ(camera.fx(), 458.654);
  EXPECT_DOUBLE_EQ(camera.cy(), 248.375);
  EXPECT_DOUBLE_EQ(camera.params()[4], -0.28340811);
  EXPECT_DOUBLE_EQ(camera.params()[7], 1.76187114e-05);
  EXPECT_DOUBLE_EQ(camera.params()[8], 0.0);  // Kalibr's radtan has no k3
  // The same camera as EuRoC's sensor.yaml gives it.
  const Camera euroc = ReadCalibration(kData + "/euroc_v101_micro/cam0/sensor.yaml");
  EXPECT_EQ(camera.params(), euroc.params());

  const std::string again = Temp("camchain_again.yaml");
  WriteKalibrCamchain(again, camera);
  EXPECT_EQ(ReadCalibration(again).params(), camera.params());
}

TEST(KalibrCamchain, EquidistantIsTheFisheyeModel) {
  const std::string path = Temp("camchain_fisheye.yaml");
  WriteFileAtomically(path,
                      "cam0:\n  camera_model: pinhole\n  distortion_model: equidistant\n"
                      "  distortion_coeffs: [0.01, -0.002, 0.0003, -0.00004]\n"
                      "  intrinsics: [280.0, 281.0, 320.0, 240.0]\n  resolution: [640, 480]\n");
  const Camera camera = ReadCalibration(path);
  EXPECT_EQ(camera.model(), CameraModelType::kFisheye);
  EXPECT_DOUBLE_EQ(camera.params()[7], -0.00004);
  const std::string again = Temp("camchain_fisheye_again.yaml");
  WriteKalibrCamchain(again, camera);
  EXPECT_EQ(ReadCalibration(again).params(), camera.params());
}

TEST(KalibrCamchain, WhatMonoTagCannotUseIsNamed) {
  const auto expect_error = [](const std::string& name, const std::string& text, const std::string& needle) {
    const std::string path = Temp(name);
    WriteFileAtomically(path, text);
    try {
      ReadCalibration(path);
      ADD_FAILURE() << name << " was read";
    } catch (const ConfigError& error) {
      EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
    }
  };
  const std::string fields = "  intrinsics: [458.0, 457.0, 367.0, 248.0]\n  resolution: [752, 480]\n";
  expect_error("kalibr_omni.yaml", "cam0:\n  camera_model: omni\n  distortion_model: radtan\n" + fields, "omni");
  expect_error("kalibr_fov.yaml", "cam0:\n  camera_model: pinhole\n  distortion_model: fov\n  distortion_coeffs: [0.9]\n" + fields,
               "fov");
  expect_error("kalibr_short.yaml",
               "cam0:\n  camera_model: pinhole\n  distortion_model: radtan\n  distortion_coeffs: [0.1, 0.2]\n" + fields,
               "distortion_coeffs");
  expect_error("kalibr_no_intrinsics.yaml", "cam0:\n  camera_model: pinhole\n  resolution: [752, 480]\n", "intrinsics");
  expect_error("kalibr_broken.yaml", "cam0:\n  intrinsics: [1, 2\n", "not valid YAML");
  // A radtan camera with k3 cannot be written as Kalibr's 4-coefficient radtan.
  const Camera with_k3(CameraModelType::kRadTan, 640, 480, {500, 500, 320, 240, 0.1, -0.2, 0.0, 0.0, 0.05});
  EXPECT_THROW(WriteKalibrCamchain(Temp("k3.yaml"), with_k3), ConfigError);
}

}  // namespace
}  // namespace monotag
