# The LibTorch layer (docs/architecture.md §2, §5): diastereo_net, and on it the two network runners
# diastereo_match_net (DISK + LightGlue) and diastereo_stereo_net (MonSter). They depend on
# LibTorch and the standard library only (nlohmann_json is used header-only and privately, so it
# adds no link dependency). Included by the top-level CMakeLists.txt after the tests folder;
# nothing here exists when DIASTEREO_WITH_TORCH is OFF.
if(DIASTEREO_WITH_TORCH)
  # diastereo_net: what both runners share (src/net, include/diastereo/net): the error type,
  # the LibTorch plumbing (device choice, one-line errors, archive extra files) and the reading
  # of diastereo.json.
  file(GLOB _net_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/net/*.cpp")
  add_library(diastereo_net STATIC ${_net_sources})
  target_include_directories(diastereo_net PUBLIC "${PROJECT_SOURCE_DIR}/include")
  # LibTorch headers warn under -Wall -Wextra; they are not our code.
  target_include_directories(diastereo_net SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
  target_link_libraries(diastereo_net PUBLIC ${TORCH_LIBRARIES}
                        PRIVATE nlohmann_json::nlohmann_json)
  target_compile_options(diastereo_net PRIVATE ${DIASTEREO_WARNINGS})
  target_compile_definitions(diastereo_net PUBLIC DIASTEREO_WITH_TORCH=1)
  set_target_properties(diastereo_net PROPERTIES POSITION_INDEPENDENT_CODE ON)

  # The learned keypoint/matching runner (DISK + LightGlue, docs/learned-matching.md).
  file(GLOB _match_net_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/match_net/*.cpp")
  add_library(diastereo_match_net STATIC ${_match_net_sources})
  target_link_libraries(diastereo_match_net PUBLIC diastereo_net
                        PRIVATE nlohmann_json::nlohmann_json)
  target_compile_options(diastereo_match_net PRIVATE ${DIASTEREO_WARNINGS})
  # AOTInductor packages (.pt2) have a C++ loader from LibTorch 2.6 on; older builds refuse them
  # with a message (docs/learned-matching.md).
  if(Torch_VERSION VERSION_GREATER_EQUAL 2.6)
    target_compile_definitions(diastereo_match_net PRIVATE DIASTEREO_WITH_AOTI=1)
  endif()
  set_target_properties(diastereo_match_net PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # The match library calls the runner for --method disk-lightglue (src/match/learned.cpp).
  target_link_libraries(diastereo_match PUBLIC diastereo_match_net)

  # The stereo network runner (MonSter, docs/monster-infer.md), on the same diastereo_net.
  file(GLOB _stereo_net_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/stereo_net/*.cpp")
  add_library(diastereo_stereo_net STATIC ${_stereo_net_sources})
  target_link_libraries(diastereo_stereo_net PUBLIC diastereo_net
                        PRIVATE nlohmann_json::nlohmann_json)
  target_compile_options(diastereo_stereo_net PRIVATE ${DIASTEREO_WARNINGS})
  if(Torch_VERSION VERSION_GREATER_EQUAL 2.6)
    target_compile_definitions(diastereo_stereo_net PRIVATE DIASTEREO_WITH_AOTI=1)
  endif()
  set_target_properties(diastereo_stereo_net PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # monster-infer's library call (src/stereo/monster_infer.cpp) runs it.
  target_link_libraries(diastereo_stereo PUBLIC diastereo_stereo_net)

  if(DIASTEREO_BUILD_TESTS)
    # Imported targets found in tests/ are local to that folder, so find GTest here as well.
    find_package(GTest REQUIRED)
    include(GoogleTest)
    # One test executable per LibTorch library: tests/<name>/*_test.cpp.
    function(diastereo_add_net_tests name)
      file(GLOB _sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/tests/${name}/*_test.cpp")
      add_executable(${name}_tests ${_sources} "${PROJECT_SOURCE_DIR}/tests/support/test_support.cpp")
      target_include_directories(${name}_tests PRIVATE "${PROJECT_SOURCE_DIR}/tests")
      target_link_libraries(${name}_tests PRIVATE diastereo_${name} GTest::gtest GTest::gtest_main)
      target_compile_options(${name}_tests PRIVATE ${DIASTEREO_WARNINGS})
      target_compile_definitions(${name}_tests PRIVATE
        DIASTEREO_DEFAULT_TEST_DATA="${DIASTEREO_TEST_DATA}"
        DIASTEREO_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
      gtest_discover_tests(${name}_tests DISCOVERY_TIMEOUT 60
                           PROPERTIES LABELS ${name} TIMEOUT 300)
    endfunction()
    diastereo_add_net_tests(match_net)
    diastereo_add_net_tests(stereo_net)

    # The real networks' Python code against the C++ runners (docs/monster.md, "Parity"):
    # Debian's python3-torch is for the system interpreter, which a pyenv/venv python3 earlier on
    # PATH would hide, so /usr/bin/python3 comes first.
    find_program(DIASTEREO_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
    find_program(DIASTEREO_PYTHON NAMES python3)
    set(_net_test_env
        "DIASTEREO_BIN_DIR=${PROJECT_BINARY_DIR}/bin"
        "DIASTEREO_DEFAULT_TEST_DATA=${DIASTEREO_TEST_DATA}"
        "DIASTEREO_DEFAULT_THIRD_PARTY=${DIASTEREO_THIRD_PARTY}"
        "PYTHONDONTWRITEBYTECODE=1")
    set(_monster_work "${PROJECT_BINARY_DIR}/tests/monster_parity")
    add_test(NAME stereo_net.monster_export
             COMMAND ${DIASTEREO_PYTHON} "${PROJECT_SOURCE_DIR}/tests/stereo_net/monster_parity.py"
                     export "${_monster_work}")
    add_test(NAME stereo_net.monster_parity
             COMMAND ${DIASTEREO_PYTHON} "${PROJECT_SOURCE_DIR}/tests/stereo_net/monster_parity.py"
                     infer "${_monster_work}")
    set_tests_properties(stereo_net.monster_export PROPERTIES FIXTURES_SETUP monster_export)
    set_tests_properties(stereo_net.monster_parity PROPERTIES FIXTURES_REQUIRED monster_export)
    add_test(NAME match_net.lightglue_parity
             COMMAND ${DIASTEREO_PYTHON} "${PROJECT_SOURCE_DIR}/tests/match_net/lightglue_parity.py"
                     "${PROJECT_BINARY_DIR}/tests/lightglue_parity")
    set_tests_properties(stereo_net.monster_export stereo_net.monster_parity
                         match_net.lightglue_parity PROPERTIES
                         LABELS "stereo_net;python" TIMEOUT 900 SKIP_RETURN_CODE 77 PROCESSORS 2
                         ENVIRONMENT "${_net_test_env}")
  endif()
endif()
