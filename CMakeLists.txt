cmake_minimum_required(VERSION 3.25)
project(chutelab VERSION 0.1.0 DESCRIPTION "Granular chute flows: PIV, PTV, DEM" LANGUAGES C CXX)

# Release unless the user asks otherwise: the whole toolkit is numerical hot loops.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CHUTELAB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CHUTELAB_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(CHUTELAB_NATIVE "Optimise for this machine's vector units (-march=native)" ON)
option(CHUTELAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(ChutelabTargets)

# Dependencies: all Debian packages (scripts/setup.sh installs them).
# imgcodecs for the tests and tools only: the program reads images through the libraries below.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(TIFF REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
# Debian's FFTW ships no CMake config for both precisions; pkg-config has them.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# PNG's IDAT stream is inflated by libdeflate (2–3× zlib's speed: PTV decodes three frames a step).
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)

add_subdirectory(core)
add_subdirectory(piv)
add_subdirectory(dem)
add_subdirectory(calib)
add_subdirectory(ptv)
add_subdirectory(data_synthetic)
add_subdirectory(validate)
add_subdirectory(demo)
add_subdirectory(app)
add_subdirectory(tools)

if(CHUTELAB_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()

if(CHUTELAB_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
