# Every dependency comes from a Debian 12 package (scripts/setup.sh installs them).
find_package(GDAL CONFIG REQUIRED)
find_package(PROJ CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d flann)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 CONFIG REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# LibTorch is optional. Debian installs its CMake package under the multiarch libdir and its
# Caffe2 config under the same prefix; look there as well as in a user-given Torch_DIR or
# CMAKE_PREFIX_PATH (a CUDA LibTorch unpacked anywhere), so nobody has to pass paths.
set(_torch_hints
  /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/Torch
  /usr/lib/cmake/Torch
  /usr/share/cmake/Torch)
find_package(Torch CONFIG QUIET HINTS ${_torch_hints})
include(CMakeDependentOption)
option(DIASTEREO_WITH_TORCH "Build the LibTorch network runners" ${Torch_FOUND})
set(DIASTEREO_TORCH_VERSION "none")
if(DIASTEREO_WITH_TORCH)
  if(NOT Torch_FOUND)
    message(FATAL_ERROR "DIASTEREO_WITH_TORCH=ON but LibTorch was not found; install libtorch-dev "
                        "or set Torch_DIR to a LibTorch's share/cmake/Torch folder")
  endif()
  set(DIASTEREO_TORCH_VERSION "${Torch_VERSION}")
  message(STATUS "LibTorch ${Torch_VERSION}: network runners enabled")
else()
  message(STATUS "LibTorch not used: network runners disabled")
endif()
