# calib: camera calibration from board images (ChArUco, chessboard), constellation layouts,
# printable markers and boards (cairo PDF/SVG). OpenCV and cairo stay private: the public
# headers speak monotag::Image and monotag::Camera.
find_package(PkgConfig REQUIRED)
pkg_check_modules(cairo REQUIRED IMPORTED_TARGET cairo)

add_library(monotag_calib
  src/calibration_board.cc
  src/camera_calibration.cc
  src/constellation_calibration.cc
  src/print_sheet.cc
)
add_library(monotag::calib ALIAS monotag_calib)
target_include_directories(monotag_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_calib
  PUBLIC monotag::core monotag::tracker
  PRIVATE monotag::frontend PkgConfig::cairo opencv_core opencv_imgproc opencv_calib3d opencv_aruco spdlog::spdlog
          monotag_warnings)
