cmake_minimum_required(VERSION 3.25)
project(diastereo VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(DiastereoDependencies)
include(DiastereoSanitize)
include(DiastereoModule)
include(DiastereoVersion)

option(DIASTEREO_BUILD_TESTS "Build the unit and end-to-end tests" ON)
# Off: the end-to-end gtest executable is not built (scripts/sanitize.sh --unit-only, which runs
# none of its cases: a quarter of the instrumented build's time); the shell e2e tests stay.
option(DIASTEREO_BUILD_E2E_TESTS "Build the end-to-end gtest executable (e2e_tests)" ON)
option(DIASTEREO_BUILD_BENCH "Build the benchmarks in bench/ (they print tables, they are not tests)" ON)
set(DIASTEREO_TEST_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data"
    CACHE PATH "Default folder of the real test data (overridden by DIASTEREO_TEST_DATA at run time)")
set(DIASTEREO_THIRD_PARTY "${CMAKE_CURRENT_SOURCE_DIR}/../shared/third_party"
    CACHE PATH "Default folder of the networks' upstream sources for the export tests (overridden by DIASTEREO_MONSTER_REPO, DIASTEREO_LIGHTGLUE_REPO, ... at run time)")

# Modules, lowest first (docs/architecture.md §2): a module links only modules listed before it.
diastereo_add_module(core DEPS Eigen3::Eigen)
diastereo_add_module(io DEPS diastereo_core GDAL::GDAL PROJ::proj nlohmann_json::nlohmann_json)
diastereo_add_module(rpc DEPS diastereo_core diastereo_io GDAL::GDAL Eigen3::Eigen nlohmann_json::nlohmann_json)
diastereo_add_module(synth DEPS diastereo_rpc diastereo_io Eigen3::Eigen)
# The synthetic scenes' ray marcher is ~10x slower instrumented, which keeps the end-to-end
# tests that render scenes out of a sanitizer run's time; OFF builds that one file plain and
# -O2 (docs/reliability.md, "Sanitizers"): every other file, every stage under test, stays
# instrumented.
option(DIASTEREO_SANITIZE_RENDERER "Instrument the synthetic renderer's ray marcher too" ON)
if(DIASTEREO_SANITIZE AND NOT DIASTEREO_SANITIZE_RENDERER)
  set_source_files_properties(src/synth/heightfield.cpp TARGET_DIRECTORY diastereo_synth
                              PROPERTIES COMPILE_OPTIONS "-fno-sanitize=all;-O2")
endif()
# The network runners' interface and their LibTorch library (loaded on first use).
include(DiastereoTorch)
# Masks (mask/mask.hpp): raster and vector files placed in an image's grid through its RPC.
diastereo_add_module(mask DEPS diastereo_rpc diastereo_io GDAL::GDAL ${OpenCV_LIBS})
target_include_directories(diastereo_mask SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
diastereo_add_module(match DEPS diastereo_mask diastereo_rpc diastereo_io diastereo_net_api ${OpenCV_LIBS} Eigen3::Eigen)
target_include_directories(diastereo_match SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
diastereo_add_module(rectify DEPS diastereo_match diastereo_rpc diastereo_io Eigen3::Eigen)
diastereo_add_module(bundle DEPS diastereo_match diastereo_rpc diastereo_io Eigen3::Eigen)
diastereo_add_module(stereo DEPS diastereo_rectify diastereo_io diastereo_net_api)
# The AVX2 / AVX-512 copies of the hot loops (core/simd.hpp) must write the bytes the SSE2 build
# writes: no fused multiply-add contraction where a target offers FMA.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(diastereo_stereo PRIVATE -ffp-contract=off)
endif()
# The generic vectors of the wide kernels and the median (src/stereo/sgm_wide_kernels.hpp,
# filters.cpp) live only inside inlined code of this module; no vector crosses a call between
# objects, so the compilers' notes on their calling convention do not apply (GCC and clang).
target_compile_options(diastereo_stereo PRIVATE -Wno-psabi)
diastereo_add_module(dsm DEPS diastereo_mask diastereo_io diastereo_core Eigen3::Eigen nlohmann_json::nlohmann_json)
# DSM scoring against ground truth (eval-mae, eval-table, eval-disparity): rasters alone.
diastereo_add_module(eval DEPS diastereo_io diastereo_core ${OpenCV_LIBS} Eigen3::Eigen)
target_include_directories(diastereo_eval SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# Ground-truth disparities of a rectified pair from a LiDAR DSM (dsm-to-disparity): the DSM
# through the pair's RPCs and rectification.
diastereo_add_module(gt DEPS diastereo_eval diastereo_rectify diastereo_match diastereo_rpc diastereo_io Eigen3::Eigen)
diastereo_add_module(triangulate DEPS diastereo_rectify diastereo_rpc diastereo_io)
diastereo_add_module(pipeline DEPS diastereo_triangulate diastereo_dsm diastereo_stereo diastereo_rectify diastereo_bundle diastereo_match)
# The command-line layer every executable shares (not a pipeline stage).
diastereo_add_module(cli DEPS diastereo_core diastereo_io GDAL::GDAL PROJ::proj ${OpenCV_LIBS} CLI11::CLI11)
target_include_directories(diastereo_cli SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(diastereo_cli PRIVATE
  DIASTEREO_TORCH_VERSION="${DIASTEREO_TORCH_VERSION}"
  DIASTEREO_GIT_SHA="${DIASTEREO_GIT_SHA}")

add_subdirectory(apps)
if(DIASTEREO_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(DIASTEREO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DIASTEREO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(DIASTEREO_WITH_TORCH AND DIASTEREO_BUILD_TESTS)
  include(DiastereoTorchTests)
endif()
