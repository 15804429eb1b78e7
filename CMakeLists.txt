cmake_minimum_required(VERSION 3.22)
project(depthgrasp VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DEPTHGRASP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DEPTHGRASP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DEPTHGRASP_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

if(DEPTHGRASP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings apply to the project's own targets only (see depthgrasp_target_defaults).
function(depthgrasp_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d rgbd video videoio)
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
find_package(OpenEXR CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)

configure_file(cmake/version.h.in ${CMAKE_BINARY_DIR}/generated/core/version.h @ONLY)

add_subdirectory(lib)
add_subdirectory(bin)
if(DEPTHGRASP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEPTHGRASP_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
