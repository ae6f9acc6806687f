find_package(GTest REQUIRED)
include(GoogleTest)

# Seconds one gtest case may take: the instrumented build runs some end-to-end cases 5x longer.
if(DIASTEREO_SANITIZE)
  set(DIASTEREO_GTEST_TIMEOUT 1200)
else()
  set(DIASTEREO_GTEST_TIMEOUT 300)
endif()

# One test executable per module: tests/<module>/*_test.cpp.
function(diastereo_add_module_tests module)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  file(GLOB _sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp")
  if(NOT _sources)
    return()
  endif()
  set(_target ${module}_tests)
  add_executable(${_target} ${_sources} support/test_support.cpp)
  target_include_directories(${_target} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(${_target} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_options(${_target} PRIVATE ${DIASTEREO_WARNINGS})
  target_compile_definitions(${_target} PRIVATE
    DIASTEREO_DEFAULT_TEST_DATA="${DIASTEREO_TEST_DATA}"
    DIASTEREO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DIASTEREO_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
  gtest_discover_tests(${_target} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS ${module} TIMEOUT ${DIASTEREO_GTEST_TIMEOUT})
endfunction()

diastereo_add_module_tests(core LIBS diastereo_core)
diastereo_add_module_tests(io LIBS diastereo_io)
diastereo_add_module_tests(rpc LIBS diastereo_rpc)
diastereo_add_module_tests(synth LIBS diastereo_synth)
diastereo_add_module_tests(mask LIBS diastereo_mask diastereo_synth)
diastereo_add_module_tests(match LIBS diastereo_match diastereo_synth)
diastereo_add_module_tests(rectify LIBS diastereo_rectify diastereo_synth diastereo_gt)
diastereo_add_module_tests(bundle LIBS diastereo_bundle diastereo_synth)
diastereo_add_module_tests(stereo LIBS diastereo_stereo diastereo_synth diastereo_gt)
diastereo_add_module_tests(dsm LIBS diastereo_dsm)
diastereo_add_module_tests(triangulate LIBS diastereo_triangulate diastereo_synth diastereo_gt)
diastereo_add_module_tests(eval LIBS diastereo_eval diastereo_synth)
diastereo_add_module_tests(pipeline LIBS diastereo_pipeline)
diastereo_add_module_tests(cli LIBS diastereo_cli)
# End-to-end tests run the real executables; they need them built first.
if(DIASTEREO_BUILD_E2E_TESTS)
  diastereo_add_module_tests(e2e LIBS diastereo_rectify diastereo_synth diastereo_eval diastereo_gt)
endif()
if(TARGET e2e_tests)
  add_dependencies(e2e_tests ${DIASTEREO_TOOLS})
  # The learned-path cases write small TorchScript models with LibTorch's own API.
  if(TARGET diastereo_torch)
    target_link_libraries(e2e_tests PRIVATE diastereo_torch)
  endif()
endif()
# A real Slurm started on this machine (scripts/slurm/submit.sh end to end); exit 77 = skipped
# when Slurm cannot run here (not root, slurm-wlm/munge missing).
add_test(NAME e2e.kill_restart
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/e2e/kill_restart_test.sh" "${PROJECT_BINARY_DIR}/bin" 10 42)
set_tests_properties(e2e.kill_restart PROPERTIES LABELS e2e TIMEOUT 600)
# The same on the real Pléiades pair, with fewer kills in CI (10 by hand: docs/reliability.md).
add_test(NAME e2e.kill_restart_pleiades
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/e2e/kill_restart_test.sh" "${PROJECT_BINARY_DIR}/bin" 3 7
                 --pleiades "${DIASTEREO_TEST_DATA}")
set_tests_properties(e2e.kill_restart_pleiades PROPERTIES LABELS e2e TIMEOUT 900 SKIP_RETURN_CODE 77)
add_test(NAME e2e.bad_input
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/e2e/bad_input_test.sh" "${PROJECT_BINARY_DIR}/bin"
                 "${DIASTEREO_TEST_DATA}")
set_tests_properties(e2e.bad_input PROPERTIES LABELS e2e TIMEOUT 600 SKIP_RETURN_CODE 77)
# Every Markdown file that code, docs and tests cite is in the repository, and every "§N" exists.
add_test(NAME docs.cited_files
         COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/docs/cited_docs_test.py"
                 "${PROJECT_SOURCE_DIR}")
set_tests_properties(docs.cited_files PROPERTIES LABELS docs TIMEOUT 60)
add_test(NAME e2e.raster_formats
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/e2e/raster_formats_test.sh" "${PROJECT_BINARY_DIR}/bin")
set_tests_properties(e2e.raster_formats PROPERTIES LABELS e2e TIMEOUT 600)
# report.html of the demo's diachronic case (a failed tile) in headless chromium; 77 = skipped
# when chromium is not installed (scripts/setup.sh installs it).
add_test(NAME e2e.report
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/e2e/report_test.sh" "${PROJECT_BINARY_DIR}/bin")
set_tests_properties(e2e.report PROPERTIES LABELS e2e TIMEOUT 180 SKIP_RETURN_CODE 77)
add_test(NAME e2e.reproduce
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/e2e/reproduce_test.sh" "${PROJECT_BINARY_DIR}/bin"
                 "${PROJECT_SOURCE_DIR}")
set_tests_properties(e2e.reproduce PROPERTIES LABELS e2e TIMEOUT 900 PROCESSORS 2)
add_test(NAME e2e.slurm
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/e2e/slurm_test.sh" "${PROJECT_BINARY_DIR}/bin")
set_tests_properties(e2e.slurm PROPERTIES LABELS e2e TIMEOUT 600 SKIP_RETURN_CODE 77
                                          PROCESSORS 2)
# scripts/finetune_monster.py on the real MonSter-vits with random weights, on a tiny synthetic
# DFC dataset (docs/finetune.md, "Tests"): /usr/bin/python3 for Debian's python3-torch (a
# pyenv/venv python3 earlier on PATH would hide it); skipped (77) without torch or MonSter's
# sources. The cases share one work folder through fixtures: the dataset first, the export
# after the overfit run whose checkpoint it exports.
find_program(DIASTEREO_FINETUNE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(DIASTEREO_FINETUNE_PYTHON NAMES python3)
set(_finetune_work "${PROJECT_BINARY_DIR}/tests/finetune")
foreach(_case dataset overfit resume export errors)
  add_test(NAME finetune.${_case}
           COMMAND ${DIASTEREO_FINETUNE_PYTHON} "${CMAKE_CURRENT_SOURCE_DIR}/scripts/finetune_test.py"
                   ${_case} "${_finetune_work}")
  set_tests_properties(finetune.${_case} PROPERTIES
                       LABELS "python" TIMEOUT 600 SKIP_RETURN_CODE 77 PROCESSORS 2
                       ENVIRONMENT "DIASTEREO_BIN_DIR=${PROJECT_BINARY_DIR}/bin;DIASTEREO_DEFAULT_TEST_DATA=${DIASTEREO_TEST_DATA};DIASTEREO_DEFAULT_THIRD_PARTY=${DIASTEREO_THIRD_PARTY};PYTHONDONTWRITEBYTECODE=1")
endforeach()
set_tests_properties(finetune.dataset PROPERTIES FIXTURES_SETUP finetune_dataset)
set_tests_properties(finetune.overfit PROPERTIES FIXTURES_REQUIRED finetune_dataset
                                                 FIXTURES_SETUP finetune_overfit)
set_tests_properties(finetune.resume finetune.errors PROPERTIES FIXTURES_REQUIRED finetune_dataset)
set_tests_properties(finetune.export PROPERTIES FIXTURES_REQUIRED "finetune_dataset;finetune_overfit")
