# The network runners (docs/architecture.md §2, §5, "LibTorch on demand"). Included by the
# top-level CMakeLists.txt before the modules that call a network (match, stereo).
#
# diastereo_net_api (always built, no LibTorch): the interface every library reaches the runners
# through and its loader (src/net/runners.cpp), plus the runners' LibTorch-free helpers that
# option checks use before any network is loaded (precision and normalisation names, tile plans,
# image preparation).
#
# diastereo_torch (only with DIASTEREO_WITH_TORCH): the shared library libdiastereo_torch.so in
# <build>/lib/diastereo, the only target that links LibTorch. It holds the DISK + LightGlue runner
# (src/match_net) and the MonSter runner (src/stereo_net) on their shared plumbing (src/net), and
# is dlopened on the first network call, so that no tool pays LibTorch's start-up unless it runs
# a network. Its sources are listed by name: the folders also hold the LibTorch-free files above.
set(_net_api_sources
    "${PROJECT_SOURCE_DIR}/src/net/runners.cpp"
    "${PROJECT_SOURCE_DIR}/src/stereo_net/precision.cpp"
    "${PROJECT_SOURCE_DIR}/src/stereo_net/prepare.cpp"
    "${PROJECT_SOURCE_DIR}/src/stereo_net/tiles.cpp"
    "${PROJECT_SOURCE_DIR}/src/match_net/preprocess.cpp")
add_library(diastereo_net_api STATIC ${_net_api_sources})
target_include_directories(diastereo_net_api PUBLIC "${PROJECT_SOURCE_DIR}/include")
target_link_libraries(diastereo_net_api PUBLIC ${CMAKE_DL_LIBS})
target_compile_options(diastereo_net_api PRIVATE ${DIASTEREO_WARNINGS})
set_target_properties(diastereo_net_api PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(DIASTEREO_WITH_TORCH)
  set(DIASTEREO_TORCH_RUNNERS_DIR "${PROJECT_BINARY_DIR}/lib/diastereo")
  # The loader looks beside the executable first (../lib/diastereo), then in this build tree.
  target_compile_definitions(diastereo_net_api
    PUBLIC DIASTEREO_WITH_TORCH=1
    PRIVATE DIASTEREO_TORCH_RUNNERS_BUILD_DIR="${DIASTEREO_TORCH_RUNNERS_DIR}")

  add_library(diastereo_torch SHARED
    "${PROJECT_SOURCE_DIR}/src/net/torch_runners.cpp"
    "${PROJECT_SOURCE_DIR}/src/net/torch_support.cpp"
    "${PROJECT_SOURCE_DIR}/src/net/metadata.cpp"
    "${PROJECT_SOURCE_DIR}/src/match_net/metadata.cpp"
    "${PROJECT_SOURCE_DIR}/src/match_net/models.cpp"
    "${PROJECT_SOURCE_DIR}/src/stereo_net/metadata.cpp"
    "${PROJECT_SOURCE_DIR}/src/stereo_net/model.cpp"
    "${PROJECT_SOURCE_DIR}/src/stereo_net/network.cpp")
  # LibTorch headers warn under -Wall -Wextra; they are not our code.
  target_include_directories(diastereo_torch SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
  # nlohmann_json is header-only and private: it adds no link dependency.
  target_link_libraries(diastereo_torch PUBLIC diastereo_net_api ${TORCH_LIBRARIES}
                        PRIVATE nlohmann_json::nlohmann_json)
  target_compile_options(diastereo_torch PRIVATE ${DIASTEREO_WARNINGS})
  # AOTInductor packages (.pt2) have a C++ loader from LibTorch 2.6 on; older builds refuse them
  # with a message (docs/learned-matching.md).
  if(Torch_VERSION VERSION_GREATER_EQUAL 2.6)
    target_compile_definitions(diastereo_torch PRIVATE DIASTEREO_WITH_AOTI=1)
  endif()
  set_target_properties(diastereo_torch PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY "${DIASTEREO_TORCH_RUNNERS_DIR}"
    # The executables never link it, they load it; only the runner tests link it directly.
    OUTPUT_NAME diastereo_torch)
  install(TARGETS diastereo_torch LIBRARY DESTINATION lib/diastereo)
endif()
