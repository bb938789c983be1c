# core/: the method of the paper, without gRPC, protobuf or SQLite
# (core/README.md). One target per folder, so that the build checks the
# direction: placerec_segmentation (Section II) and placerec_places
# (Section III) each know placerec_core's basics and not each other;
# placerec_flags binds both to the command line for the server and the CLI.
add_library(placerec_core
  status.cc
  scene.cc
  image_decode.cc
  png_rows.cc
  png_deflate.cc
  block_averager.cc
  sift.cc
  sequence.cc
  evaluation.cc
  thumbnail.cc
  opencv_threads.cc
)
target_include_directories(placerec_core PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(placerec_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# libpng and libdeflate directly: core/png_rows.h decodes a large PNG a
# row at a time, core/png_deflate.h the common 8-bit ones in one inflate.
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
target_link_libraries(placerec_core PUBLIC ${OpenCV_LIBS} PRIVATE PNG::PNG PkgConfig::LIBDEFLATE)
target_compile_options(placerec_core PRIVATE ${PLACEREC_WARNINGS})

add_subdirectory(segmentation)
add_subdirectory(places)
add_subdirectory(flags)
