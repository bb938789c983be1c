cmake_minimum_required(VERSION 3.25)
project(placerec VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(PLACEREC_BUILD_TESTS "Build the GoogleTest suite and benchmarks" ON)
set(PLACEREC_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Shared photos with ground truth; the PLACEREC_DATA environment variable overrides it at run time")

# Warnings on for our own code; third-party headers come in as SYSTEM includes.
set(PLACEREC_WARNINGS -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic)

# Instrumented builds (tests/README.md "Sanitizers"), for every target:
# PLACEREC_SANITIZE=address (ASan + UBSan) or thread (TSan) with gcc or clang,
# scripts/sanitize.sh; PLACEREC_FUZZ with clang for the libFuzzer targets of
# tests/fuzz, scripts/fuzz.sh. Debian's OpenCV, gRPC and protobuf stay
# uninstrumented.
set(PLACEREC_SANITIZE "" CACHE STRING "Build with sanitizers: address (ASan+UBSan), thread (TSan), or empty")
set_property(CACHE PLACEREC_SANITIZE PROPERTY STRINGS "" address thread)
option(PLACEREC_FUZZ "Build the libFuzzer targets of tests/fuzz (clang 14+, with ASan+UBSan)" OFF)
if(PLACEREC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR CMAKE_CXX_COMPILER_VERSION VERSION_LESS 14)
    message(FATAL_ERROR "PLACEREC_FUZZ needs clang 14 or newer (-DCMAKE_CXX_COMPILER=clang++-14), "
                        "not ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
  endif()
  if(NOT PLACEREC_SANITIZE STREQUAL "")
    message(FATAL_ERROR "PLACEREC_FUZZ brings its own sanitizers: leave PLACEREC_SANITIZE empty")
  endif()
  # Coverage feedback in every target; libFuzzer's main() is linked into the
  # fuzz targets only (-fsanitize=fuzzer in tests/fuzz).
  set(PLACEREC_SANITIZER_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
      -fno-omit-frame-pointer)
elseif(PLACEREC_SANITIZE STREQUAL "address")
  set(PLACEREC_SANITIZER_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
elseif(PLACEREC_SANITIZE STREQUAL "thread")
  set(PLACEREC_SANITIZER_FLAGS -fsanitize=thread -fno-omit-frame-pointer)
elseif(NOT PLACEREC_SANITIZE STREQUAL "")
  message(FATAL_ERROR "PLACEREC_SANITIZE is address, thread or empty, not '${PLACEREC_SANITIZE}'")
endif()
add_compile_options(${PLACEREC_SANITIZER_FLAGS})
add_link_options(${PLACEREC_SANITIZER_FLAGS})

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d flann calib3d ximgproc)
find_package(Eigen3 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)

# SuiteSparse 5.12 on Debian ships neither a CMake config nor a pkg-config file.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
add_library(SuiteSparse::CHOLMOD INTERFACE IMPORTED)
set_target_properties(SuiteSparse::CHOLMOD PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "${CHOLMOD_INCLUDE_DIR}"
  INTERFACE_LINK_LIBRARIES "${CHOLMOD_LIBRARY};${SUITESPARSECONFIG_LIBRARY}")

add_subdirectory(proto)
add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(clients)
add_subdirectory(server)

if(PLACEREC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
