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
diastereo_add_module_tests(e2e LIBS diastereo_rectify diastereo_synth diastereo_eval diastereo_gt)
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
add_test(NAME e2e.reproduce
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/e2e/reproduce_test.sh" "${PROJECT_BINARY_DIR}/bin"
                 "${PROJECT_SOURCE_DIR}")
set_tests_properties(e2e.reproduce PROPERTIES LABELS e2e TIMEOUT 900 PROCESSORS 2)
add_test(NAME e2e.slurm
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/e2e/slurm_test.sh" "${PROJECT_BINARY_DIR}/bin")
set_tests_properties(e2e.slurm PROPERTIES LABELS e2e TIMEOUT 600 SKIP_RETURN_CODE 77
                                          PROCESSORS 2)
