# core/'s basics here; the two halves of the method in segmentation/ and places/.
placerec_add_test(image_decode_test SOURCES image_decode_test.cc)
find_package(PNG REQUIRED)
placerec_add_test(png_rows_test SOURCES png_rows_test.cc LIBS PNG::PNG)
placerec_add_test(opencv_threads_test SOURCES opencv_threads_test.cc)
placerec_add_test(sequence_test SOURCES sequence_test.cc)
placerec_add_test(evaluation_test SOURCES evaluation_test.cc LABEL data)
# Both halves on a shared sequence: castle-P30's loop closed, fountain-P11 without a false one.
placerec_add_test(loop_closing_test SOURCES loop_closing_test.cc LABEL data
  LIBS placerec_segmentation placerec_places)

add_subdirectory(segmentation)
add_subdirectory(places)
