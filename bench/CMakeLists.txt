# Benchmarks: programs that print tables and ratios against peer implementations. They are not
# tests (nothing is asserted) and are not run by ctest.
add_executable(stereo_bench stereo_bench.cpp)
target_include_directories(stereo_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(stereo_bench PRIVATE diastereo_stereo diastereo_gt diastereo_synth ${OpenCV_LIBS})
target_compile_options(stereo_bench PRIVATE ${DIASTEREO_WARNINGS})
target_compile_definitions(stereo_bench PRIVATE DIASTEREO_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
                                               DIASTEREO_DEFAULT_TEST_DATA="${DIASTEREO_TEST_DATA}")
set_target_properties(stereo_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

add_executable(rasterize_bench rasterize_bench.cpp)
target_link_libraries(rasterize_bench PRIVATE diastereo_dsm)
target_compile_options(rasterize_bench PRIVATE ${DIASTEREO_WARNINGS})
set_target_properties(rasterize_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")

add_executable(dsm_compare dsm_compare.cpp)
target_link_libraries(dsm_compare PRIVATE diastereo_eval)
target_compile_options(dsm_compare PRIVATE ${DIASTEREO_WARNINGS})
set_target_properties(dsm_compare PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
