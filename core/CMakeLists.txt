# core/: the method of the paper, without gRPC, protobuf or SQLite
# (core/README.md). One target per folder, so that the build checks the
# direction: placerec_segmentation (Section II) and placerec_places
# (Section III) each know placerec_core's basics and not each other;
# placerec_flags binds both to the command line for the server and the CLI.
add_library(placerec_core
  status.cc
  scene.cc
  image_decode.cc
  sift.cc
  sequence.cc
  evaluation.cc
  thumbnail.cc
  opencv_threads.cc
)
target_include_directories(placerec_core PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(placerec_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(placerec_core PUBLIC ${OpenCV_LIBS})
target_compile_options(placerec_core PRIVATE ${PLACEREC_WARNINGS})

add_subdirectory(segmentation)
add_subdirectory(places)
add_subdirectory(flags)
