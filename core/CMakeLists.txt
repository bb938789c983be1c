add_library(placerec_core
  status.cc
  image_decode.cc
  sift.cc
  felzenszwalb.cc
  superpixels.cc
  superpixel_graph.cc
  color.cc
  sky_ground.cc
  dirichlet_solver.cc
  random_walker.cc
  jigsaw.cc
  saliency.cc
  pipeline.cc
  sequence.cc
  evaluation.cc
  descriptor_arena.cc
  descriptor_distance.cc
  object_matcher.cc
  frame_matcher.cc
  min_hash.cc
  descriptor_codes.cc
  landmark_index.cc
  place_database.cc
  thumbnail.cc
  opencv_threads.cc
  sift_database.cc
  sift_ransac_detector.cc
)
target_include_directories(placerec_core PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(placerec_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(placerec_core
  PUBLIC ${OpenCV_LIBS} Eigen3::Eigen
  PRIVATE SuiteSparse::CHOLMOD spdlog::spdlog)
target_compile_options(placerec_core PRIVATE ${PLACEREC_WARNINGS})
