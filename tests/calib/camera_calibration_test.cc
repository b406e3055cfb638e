// Camera calibration from board images: OpenCV's own ChArUco photos against OpenCV's
// calibration of them, and rendered chessboards of a known camera.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "monotag/calib/camera_calibration.h"
#include "monotag/core/errors.h"

namespace monotag::calib {
namespace {

Image FromMat(const cv::Mat& gray) {
  Image image(gray.cols, gray.rows, 1);
  for (int y = 0; y < gray.rows; ++y) std::copy(gray.ptr(y), gray.ptr(y) + gray.cols, image.pixels.begin() + y * gray.cols);
  return image;
}

NamedView Detect(const std::string& name, const cv::Mat& gray, const BoardSpec& board) {
  NamedView view;
  view.name = name;
  view.width = gray.cols;
  view.height = gray.rows;
  view.view = DetectBoard(FromMat(gray), board);
  return view;
}

// The printed board as an image: `margin` white squares around it, the top-left square black.
cv::Mat ChessboardTexture(const BoardSpec& board, int px_per_square, int margin) {
  const int cols = board.squares_x + 2 * margin, rows = board.squares_y + 2 * margin;
  cv::Mat texture(rows * px_per_square, cols * px_per_square, CV_8UC1, cv::Scalar(235));
  for (int r = 0; r < board.squares_y; ++r)
    for (int c = 0; c < board.squares_x; ++c)
      if ((r + c) % 2 == 0)
        cv::rectangle(texture, cv::Rect((c + margin) * px_per_square, (r + margin) * px_per_square, px_per_square, px_per_square),
                      cv::Scalar(20), cv::FILLED);
  return texture;
}

// A chessboard of `board`'s squares seen by a pinhole camera K at `rvec`, `tvec`
// (board frame: origin at the outer corner of the first square, z = 0), drawn by warping a
// finely drawn board image with the homography.
cv::Mat RenderChessboard(const BoardSpec& board, const cv::Matx33d& k, const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  constexpr int kPxPerSquare = 60, kMargin = 1;  // a white square's width of margin
  const cv::Mat texture = ChessboardTexture(board, kPxPerSquare, kMargin);
  // texture pixel -> board metres -> image.
  const double m_per_px = board.square_m / kPxPerSquare;
  const cv::Matx33d texture_to_board(m_per_px, 0, -kMargin * board.square_m, 0, m_per_px, -kMargin * board.square_m, 0, 0, 1);
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  const cv::Matx33d board_to_image = k * cv::Matx33d(r(0, 0), r(0, 1), tvec[0], r(1, 0), r(1, 1), tvec[1], r(2, 0), r(2, 1), tvec[2]);
  // Pixel centres sit at whole coordinates in both images (OpenCV's convention, and K's):
  // texture pixel i spans [i - 0.5, i + 0.5], so its left edge is at board x 0 + margin.
  const cv::Matx33d half(1, 0, 0.5, 0, 1, 0.5, 0, 0, 1);
  cv::Mat image;
  cv::warpPerspective(texture, image, cv::Mat(board_to_image * texture_to_board * half), cv::Size(640, 480),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  return image;
}

TEST(CameraCalibration, OpenCvCharucoPhotosGiveOpenCvsCalibration) {
  BoardSpec board;  // 5x7 squares of 40 mm, 20 mm DICT_6X6_250 markers: the photos' board
  std::vector<NamedView> views;
  for (int i = 0; i < 4; ++i) {
    const std::string path = std::string(MONOTAG_DATA_DIR) + "/opencv_charuco/img_0" + std::to_string(i) + ".jpg";
    const cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(gray.empty()) << path;
    views.push_back(Detect(path, gray, board));
    EXPECT_GE(views.back().view.pixels.size(), 20u) << path;
  }
  CameraCalibrationOptions options;
  options.model = "radtan";
  const CameraCalibrationResult result = CalibrateCamera(views, options);
  // OpenCV's calibration of the same photos (data/opencv_charuco/tutorial_camera_charuco.yml):
  // fx 452.51, fy 456.77, cx 317.70, cy 277.75, RMS 0.182 px.
  EXPECT_NEAR(result.camera.fx(), 452.51, 0.02 * 452.51);
  EXPECT_NEAR(result.camera.fy(), 456.77, 0.02 * 456.77);
  EXPECT_NEAR(result.camera.cx(), 317.70, 5.0);
  EXPECT_NEAR(result.camera.cy(), 277.75, 5.0);
  EXPECT_LT(result.rms_px, 0.3);
  for (const CalibrationViewReport& v : result.views) EXPECT_TRUE(v.used) << v.name;
  EXPECT_GT(result.coverage, 0.2);
  EXPECT_LT(result.coverage, 0.5);  // four photos of the board near the middle
}

class RenderedChessboards : public ::testing::Test {
 protected:
  BoardSpec board_;
  cv::Matx33d k_{520.0, 0, 322.0, 0, 515.0, 236.0, 0, 0, 1};
  std::vector<NamedView> views_;

  void SetUp() override {
    board_.type = "chessboard";
    board_.squares_x = 9;
    board_.squares_y = 7;
    board_.square_m = 0.03;
    // Tilted views from 0.45-0.6 m, the board centred at (0.135, 0.105) m.
    const double tilts[][3] = {{0.0, 0.0, 0.0}, {0.35, 0.0, 0.1}, {-0.35, 0.1, 0.0}, {0.0, 0.4, -0.1},
                               {0.1, -0.4, 0.2}, {0.3, 0.3, 0.0}, {-0.25, -0.3, -0.2}, {0.2, -0.1, 0.5}};
    int index = 0;
    for (const auto& t : tilts) {
      const cv::Vec3d rvec(t[0], t[1], t[2]);
      cv::Matx33d r;
      cv::Rodrigues(rvec, r);
      const cv::Vec3d centre(0.135, 0.105, 0.0);
      const cv::Vec3d offset(0.03 * std::sin(index), 0.02 * std::cos(index), 0.45 + 0.02 * index);
      const cv::Vec3d tvec = offset - r * centre;  // the board centre ahead of the camera
      views_.push_back(Detect("view" + std::to_string(index++), RenderChessboard(board_, k_, rvec, tvec), board_));
    }
  }
};

TEST_F(RenderedChessboards, APinholeCalibrationFindsTheCameraThatRenderedThem) {
  for (const NamedView& view : views_) ASSERT_EQ(static_cast<int>(view.view.pixels.size()), board_.NumCorners()) << view.name;
  CameraCalibrationOptions options;
  options.model = "pinhole";
  const CameraCalibrationResult result = CalibrateCamera(views_, options);
  std::printf("rendered chessboards: fx %.3f fy %.3f cx %.3f cy %.3f, RMS %.3f px\n", result.camera.fx(),
              result.camera.fy(), result.camera.cx(), result.camera.cy(), result.rms_px);
  EXPECT_NEAR(result.camera.fx(), 520.0, 0.005 * 520.0);
  EXPECT_NEAR(result.camera.fy(), 515.0, 0.005 * 515.0);
  EXPECT_NEAR(result.camera.cx(), 322.0, 1.5);
  EXPECT_NEAR(result.camera.cy(), 236.0, 1.5);
  EXPECT_LT(result.rms_px, 0.2);
  EXPECT_TRUE(result.camera.distortion().empty());
}

TEST_F(RenderedChessboards, AViewWithWrongCornersIsDroppedAndTheRestCalibrated) {
  std::vector<NamedView> views = views_;
  // Corners dragged by up to 4 px (a board that moved during the exposure, a bent print).
  for (size_t i = 0; i < views[3].view.pixels.size(); ++i)
    views[3].view.pixels[i] += Eigen::Vector2d(4.0 * std::sin(1.7 * i), 4.0 * std::cos(2.3 * i));
  CameraCalibrationOptions options;
  options.model = "pinhole";
  const CameraCalibrationResult result = CalibrateCamera(views, options);
  EXPECT_FALSE(result.views[3].used);
  EXPECT_EQ(result.views[3].reason, "outlier");
  EXPECT_GT(result.views[3].rms_px, 1.0);
  for (size_t v = 0; v < views.size(); ++v)
    if (v != 3) {
      EXPECT_TRUE(result.views[v].used) << v;
    }
  EXPECT_NEAR(result.camera.fx(), 520.0, 0.005 * 520.0);
  EXPECT_LT(result.rms_px, 0.2);
}

TEST_F(RenderedChessboards, TooFewViewsAndMixedSizesAreRefused) {
  CameraCalibrationOptions options;
  options.model = "pinhole";
  std::vector<NamedView> two(views_.begin(), views_.begin() + 2);
  NamedView blank = two[0];
  blank.view = BoardView();
  two.push_back(blank);
  try {
    CalibrateCamera(two, options);
    FAIL() << "two views calibrated";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("found in 2 of 3 images"), std::string::npos) << error.what();
  }
  std::vector<NamedView> mixed = views_;
  mixed[2].width = 1280;
  EXPECT_THROW(CalibrateCamera(mixed, options), ConfigError);
  options.model = "omni";
  EXPECT_THROW(CalibrateCamera(views_, options), ConfigError);
}

// A chessboard seen through a camera model with distortion: every pixel's ray (the model's
// own unprojection) meets the board plane, which is sampled there.
cv::Mat RenderDistortedChessboard(const BoardSpec& board, const Camera& camera, const cv::Vec3d& rvec,
                                  const cv::Vec3d& tvec) {
  constexpr int kPxPerSquare = 80, kMargin = 1;
  const cv::Mat texture = ChessboardTexture(board, kPxPerSquare, kMargin);
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  const Eigen::Matrix3d board_from_camera_rotation = (Eigen::Matrix3d() << r(0, 0), r(1, 0), r(2, 0), r(0, 1), r(1, 1),
                                                      r(2, 1), r(0, 2), r(1, 2), r(2, 2)).finished();
  const Eigen::Vector3d camera_in_board = -board_from_camera_rotation * Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  cv::Mat map_x(camera.height(), camera.width(), CV_32F, cv::Scalar(-1)), map_y(camera.height(), camera.width(), CV_32F, cv::Scalar(-1));
  const double px_per_m = kPxPerSquare / board.square_m;
  for (int y = 0; y < camera.height(); ++y)
    for (int x = 0; x < camera.width(); ++x) {
      const auto ray = camera.Unproject(Eigen::Vector2d(x, y));
      if (!ray) continue;
      const Eigen::Vector3d d = board_from_camera_rotation * *ray;
      if (d.z() * camera_in_board.z() >= 0) continue;  // parallel or pointing away
      const double s = -camera_in_board.z() / d.z();
      const Eigen::Vector3d hit = camera_in_board + s * d;
      // Texture pixel centres at whole coordinates; the board origin at the margin's edge.
      map_x.at<float>(y, x) = static_cast<float>((hit.x() + kMargin * board.square_m) * px_per_m - 0.5);
      map_y.at<float>(y, x) = static_cast<float>((hit.y() + kMargin * board.square_m) * px_per_m - 0.5);
    }
  cv::Mat image;
  cv::remap(texture, image, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  return image;
}

void ExpectIntrinsicsWithinHalfAPercent(const Camera& truth, const std::string& model) {
  BoardSpec board;
  board.type = "chessboard";
  board.squares_x = 9;
  board.squares_y = 7;
  board.square_m = 0.03;
  const double tilts[][3] = {{0.0, 0.0, 0.0},   {0.4, 0.0, 0.1},    {-0.4, 0.1, 0.0},  {0.0, 0.45, -0.1}, {0.1, -0.45, 0.2},
                             {0.35, 0.35, 0.0}, {-0.3, -0.35, -0.2}, {0.2, -0.1, 0.5}, {-0.2, 0.3, 0.3},  {0.3, -0.3, -0.4}};
  std::vector<NamedView> views;
  int index = 0;
  for (const auto& t : tilts) {
    const cv::Vec3d rvec(t[0], t[1], t[2]);
    cv::Matx33d r;
    cv::Rodrigues(rvec, r);
    // The board towards the image corners too, where the distortion is strongest.
    const cv::Vec3d offset(0.06 * std::sin(1.3 * index), 0.045 * std::cos(1.7 * index), 0.36 + 0.015 * (index % 4));
    const cv::Vec3d tvec = offset - r * cv::Vec3d(0.135, 0.105, 0.0);
    views.push_back(Detect("view" + std::to_string(index++), RenderDistortedChessboard(board, truth, rvec, tvec), board));
  }
  int found = 0;
  for (const NamedView& v : views) found += !v.view.pixels.empty();
  ASSERT_GE(found, 8) << model;
  CameraCalibrationOptions options;
  options.model = model;
  const CameraCalibrationResult result = CalibrateCamera(views, options);
  const Camera& c = result.camera;
  std::printf("%s boards (%d views): fx %.3f fy %.3f cx %.3f cy %.3f against %.1f %.1f %.1f %.1f, RMS %.3f px\n",
              model.c_str(), found, c.fx(), c.fy(), c.cx(), c.cy(), truth.fx(), truth.fy(), truth.cx(), truth.cy(),
              result.rms_px);
  EXPECT_NEAR(c.fx(), truth.fx(), 0.005 * truth.fx()) << model;
  EXPECT_NEAR(c.fy(), truth.fy(), 0.005 * truth.fy()) << model;
  EXPECT_NEAR(c.cx(), truth.cx(), 0.005 * truth.cx()) << model;
  EXPECT_NEAR(c.cy(), truth.cy(), 0.005 * truth.cy()) << model;
  EXPECT_LT(result.rms_px, 0.3) << model;
}

TEST(CameraCalibration, RadtanBoardsGiveTheRenderingCameraWithinHalfAPercent) {
  ExpectIntrinsicsWithinHalfAPercent(
      Camera(CameraModelType::kRadTan, 640, 480, {430.0, 428.0, 318.0, 242.0, -0.28, 0.09, 0.0008, -0.0005, 0.0}), "radtan");
}

TEST(CameraCalibration, FisheyeBoardsGiveTheRenderingCameraWithinHalfAPercent) {
  ExpectIntrinsicsWithinHalfAPercent(
      Camera(CameraModelType::kFisheye, 640, 480, {285.0, 284.0, 321.0, 238.0, 0.04, -0.01, 0.003, -0.001}), "fisheye");
}

TEST(BoardSpec, BadBoardsAreNamed) {
  BoardSpec board;
  EXPECT_NO_THROW(board.Validate());
  EXPECT_THROW(ParseSquares("5by7", &board), ConfigError);
  EXPECT_THROW(ParseSquares("5x", &board), ConfigError);
  ParseSquares("6x9", &board);
  EXPECT_EQ(board.squares_x, 6);
  EXPECT_EQ(board.squares_y, 9);
  board.marker_m = 0.05;  // larger than the 0.04 m square
  EXPECT_THROW(board.Validate(), ConfigError);
  board.marker_m = 0.02;
  board.dictionary = "DICT_7X7_9";
  EXPECT_THROW(board.Validate(), ConfigError);
  board.dictionary = "DICT_6X6_250";
  board.type = "circles";
  EXPECT_THROW(board.Validate(), ConfigError);
}

}  // namespace
}  // namespace monotag::calib
