# plugins: the built-in marker detectors (aruco, apriltag), the external-plugin loader and
# an example external plugin. Detector library headers stay in their .cc files.
find_package(apriltag REQUIRED)

add_library(monotag_plugins
  src/apriltag_detector.cc
  src/aruco_detector.cc
  src/detector_registry.cc
  src/external_detector.cc
  src/fast_square_detection.cc
)
add_library(monotag::plugins ALIAS monotag_plugins)
target_include_directories(monotag_plugins PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_plugins
  PUBLIC monotag::frontend
  PRIVATE apriltag::apriltag opencv_core opencv_imgproc opencv_aruco ${CMAKE_DL_LIBS} monotag_warnings)

# Example external plugin: a shared library with only the C entry point exported.
add_library(monotag_example_detector MODULE example_external/example_detector.cc)
target_include_directories(monotag_example_detector PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_example_detector PRIVATE opencv_core opencv_aruco nlohmann_json::nlohmann_json)
set_target_properties(monotag_example_detector PROPERTIES CXX_VISIBILITY_PRESET hidden)

# A plugin built against another ABI version, to test the loader's refusal.
add_library(monotag_wrong_abi_detector MODULE example_external/wrong_abi_detector.cc)
target_include_directories(monotag_wrong_abi_detector PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
