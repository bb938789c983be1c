placerec_add_test(range_tree_test SOURCES range_tree_test.cc LIBS placerec_places)
placerec_add_test(descriptor_arena_test SOURCES descriptor_arena_test.cc LIBS placerec_places)
placerec_add_test(min_hash_test SOURCES min_hash_test.cc LIBS placerec_places)
placerec_add_test(descriptor_codes_test SOURCES descriptor_codes_test.cc LIBS placerec_places)
placerec_add_test(sift_database_test SOURCES sift_database_test.cc LABEL data LIBS placerec_places)
placerec_add_test(place_database_test SOURCES place_database_test.cc LIBS placerec_places)
placerec_add_test(object_matcher_test SOURCES object_matcher_test.cc LIBS placerec_places)
# The matcher on real descriptors: the pipeline makes them.
placerec_add_test(object_matcher_data_test SOURCES object_matcher_data_test.cc LABEL data
  LIBS placerec_places placerec_segmentation)
placerec_add_test(sift_ransac_detector_test SOURCES sift_ransac_detector_test.cc LABEL data LIBS placerec_places)
placerec_add_test(frame_matcher_test SOURCES frame_matcher_test.cc LABEL data
  LIBS placerec_places placerec_segmentation)
placerec_add_test(descriptor_cells_test SOURCES descriptor_cells_test.cc LABEL data
  LIBS placerec_places placerec_segmentation)
