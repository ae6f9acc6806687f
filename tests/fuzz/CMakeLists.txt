# libFuzzer targets (DIASTEREO_FUZZ, clang only): one executable per *_fuzz.cpp, each linking the
# library it fuzzes with the fuzzer's main. scripts/fuzz.sh runs them with their seed corpora
# (tests/fuzz/corpus/<target>/ plus files of ../shared/data and the tests).
file(GLOB _fuzz_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp")
set(DIASTEREO_FUZZ_TARGETS "")
foreach(_source ${_fuzz_sources})
  get_filename_component(_name ${_source} NAME_WE)
  add_executable(${_name} ${_source})
  target_link_libraries(${_name} PRIVATE diastereo_pipeline diastereo_bundle diastereo_eval)
  target_compile_options(${_name} PRIVATE ${DIASTEREO_WARNINGS})
  target_link_options(${_name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/fuzz")
  list(APPEND DIASTEREO_FUZZ_TARGETS ${_name})
endforeach()
add_custom_target(fuzzers DEPENDS ${DIASTEREO_FUZZ_TARGETS})
