# Warnings are errors on our own code only; dependency headers come in as SYSTEM includes.
set(DIASTEREO_WARNINGS -Wall -Wextra -Werror -Wno-error=deprecated-declarations)
# GCC 12's libstdc++ raises a false -Wrestrict on ordinary std::string concatenation at -O2
# (GCC bug 105329); it is no finding about our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND DIASTEREO_WARNINGS -Wno-restrict)
endif()

# diastereo_add_module(<name> DEPS <targets>...): the static library diastereo_<name> built from
# src/<name>/*.cpp with public headers in include/diastereo/<name>/.
function(diastereo_add_module name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB _sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/${name}/*.cpp")
  if(NOT _sources)
    message(FATAL_ERROR "module ${name} has no sources in src/${name}/")
  endif()
  add_library(diastereo_${name} STATIC ${_sources})
  target_include_directories(diastereo_${name} PUBLIC "${PROJECT_SOURCE_DIR}/include")
  target_link_libraries(diastereo_${name} PUBLIC ${ARG_DEPS} OpenMP::OpenMP_CXX)
  target_compile_options(diastereo_${name} PRIVATE ${DIASTEREO_WARNINGS})
  set_target_properties(diastereo_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# diastereo_add_tool(<executable> LIBS <targets>...): apps/<executable>.cpp.
function(diastereo_add_tool name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} "${PROJECT_SOURCE_DIR}/apps/${name}.cpp")
  target_link_libraries(${name} PRIVATE diastereo_cli ${ARG_LIBS})
  target_compile_options(${name} PRIVATE ${DIASTEREO_WARNINGS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
  # A tool loads the network runners when it first runs a network (net/runners.hpp): building
  # it builds them too, without linking them.
  if(TARGET diastereo_torch)
    add_dependencies(${name} diastereo_torch)
  endif()
  install(TARGETS ${name} RUNTIME DESTINATION bin)
endfunction()
