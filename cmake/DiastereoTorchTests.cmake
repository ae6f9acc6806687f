# The runner tests (docs/architecture.md §5): one gtest executable per runner, linked to
# libdiastereo_torch.so directly, and the Python parity checks against the real networks' code.
# Included after tests/ when DIASTEREO_WITH_TORCH and DIASTEREO_BUILD_TESTS are on.

# Imported targets found in tests/ are local to that folder, so find GTest here as well.
find_package(GTest REQUIRED)
include(GoogleTest)
# One test executable per runner: tests/<name>/*_test.cpp.
function(diastereo_add_net_tests name)
  file(GLOB _sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/tests/${name}/*_test.cpp")
  add_executable(${name}_tests ${_sources} "${PROJECT_SOURCE_DIR}/tests/support/test_support.cpp")
  target_include_directories(${name}_tests PRIVATE "${PROJECT_SOURCE_DIR}/tests")
  target_link_libraries(${name}_tests PRIVATE diastereo_torch nlohmann_json::nlohmann_json
                        GTest::gtest GTest::gtest_main)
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
