# Section III of the paper: the range tree of landmarks, object matching, the
# place database and its loop decision, and the full-SIFT baseline.
add_library(placerec_places
  descriptor_arena.cc
  descriptor_distance.cc
  descriptor_kernels.cc
  descriptor_rows.cc
  descriptor_cells.cc
  homography_ransac.cc
  object_matcher.cc
  frame_matcher.cc
  min_hash.cc
  descriptor_codes.cc
  sketch_buckets.cc
  landmark_index.cc
  place_database.cc
  place_database_index.cc
  place_database_compare.cc
  place_database_rehearsal.cc
  place_database_retention.cc
  sift_database.cc
  sift_ransac_detector.cc
)
target_link_libraries(placerec_places PUBLIC placerec_core)
target_compile_options(placerec_places PRIVATE ${PLACEREC_WARNINGS})
