# eval: trajectory evaluation (alignment, ATE, RPE, coverage) shared by `monotag eval`,
# the benchmarks and the tests.
add_library(monotag_eval
  src/estimate.cc
  src/evaluate.cc
  src/reference.cc
)
add_library(monotag::eval ALIAS monotag_eval)
target_include_directories(monotag_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(monotag_eval PUBLIC monotag::core PRIVATE monotag_warnings)
