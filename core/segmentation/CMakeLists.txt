# Section II of the paper: an image to its salient objects (SceneDescription).
add_library(placerec_segmentation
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
)
target_link_libraries(placerec_segmentation
  PUBLIC placerec_core
  PRIVATE Eigen3::Eigen SuiteSparse::CHOLMOD)
target_compile_options(placerec_segmentation PRIVATE ${PLACEREC_WARNINGS})
