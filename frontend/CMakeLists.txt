# frontend: recordings, calibration files, (later) ORB, masks, marker detection and admission.
# OpenCV is a private dependency: public headers speak monotag::Image.
add_library(monotag_frontend
  src/calibration_io.cc
  src/corner_refinement.cc
  src/image_convert.cc
  src/kalibr_camchain.cc
  src/marker_admission.cc
  src/marker_config.cc
  src/marker_detector.cc
  src/marker_dictionary.cc
  src/marker_observation_json.cc
  src/orb_extractor.cc
  src/orb_matcher.cc
  src/png_gray8.cc
  src/recording.cc
)
add_library(monotag::frontend ALIAS monotag_frontend)
# libdeflate: the inflate of the greyscale PNG fast path (src/png_gray8.h).
find_package(PkgConfig REQUIRED)
pkg_check_modules(libdeflate REQUIRED IMPORTED_TARGET GLOBAL libdeflate)
target_include_directories(monotag_frontend PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_frontend
  PUBLIC monotag::core nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_calib3d opencv_features2d opencv_aruco opencv_imgproc opencv_imgcodecs opencv_videoio spdlog::spdlog
          yaml-cpp PkgConfig::libdeflate monotag_warnings)
