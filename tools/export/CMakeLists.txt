# export: a finished run's trajectories and maps in other tools' formats (`monotag export`):
# TUM, EuRoC, KITTI, a COLMAP text model, PLY, and an HDF5 training file (libhdf5).
# The serial library (Debian's libhdf5-dev also ships an MPI one): through pkg-config, since
# CMake's FindHDF5 needs the C language enabled.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MONOTAG_HDF5 REQUIRED IMPORTED_TARGET hdf5-serial)
add_library(monotag_export
  src/run_records.cc
  src/trajectory_export.cc
  src/map_export.cc
  src/hdf5_export.cc
)
add_library(monotag::export ALIAS monotag_export)
target_include_directories(monotag_export PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_export PUBLIC monotag::core PRIVATE PkgConfig::MONOTAG_HDF5 monotag_warnings)
