# Benchmarks: run by hand, never by ctest (figures, not pass/fail).
add_library(placerec_bench_support STATIC bench_support.cc)
target_include_directories(placerec_bench_support PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(placerec_bench_support PUBLIC placerec_segmentation)
target_compile_options(placerec_bench_support PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec-bench-pipeline pipeline_bench.cc)
target_link_libraries(placerec-bench-pipeline PRIVATE placerec_flags placerec_bench_support)
target_compile_options(placerec-bench-pipeline PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec-bench-scale
  scale/scale_main.cc
  scale/scenes.cc
  scale/baseline_run.cc
  scale/ours_run.cc
  scale/report.cc
  scale/process_memory.cc
  scale/mapped_descriptors.cc
  scale/search_report.cc
)
target_link_libraries(placerec-bench-scale PRIVATE placerec_places placerec_bench_support CLI11::CLI11)
target_compile_options(placerec-bench-scale PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec-bench-matcher matcher_bench.cc)
target_link_libraries(placerec-bench-matcher PRIVATE placerec_places placerec_bench_support CLI11::CLI11)
target_compile_options(placerec-bench-matcher PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec-bench-storage storage_bench.cc)
target_link_libraries(placerec-bench-storage PRIVATE placerec_storage placerec_bench_support CLI11::CLI11)
target_compile_options(placerec-bench-storage PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec-bench-frame-matching frame_matching_bench.cc)
target_link_libraries(placerec-bench-frame-matching PRIVATE placerec_places placerec_bench_support CLI11::CLI11)
target_compile_options(placerec-bench-frame-matching PRIVATE ${PLACEREC_WARNINGS})

# Issue 17: answer time and peak memory of maximum-size frames on a real server.
add_executable(placerec-bench-frames frame_cost_bench.cc)
target_link_libraries(placerec-bench-frames PRIVATE placerec_server_test_support placerec_bench_support CLI11::CLI11)
target_compile_options(placerec-bench-frames PRIVATE ${PLACEREC_WARNINGS})
add_dependencies(placerec-bench-frames placerec-server)

# Issue 16: the index server's frames/s from ready descriptions, and the bytes between the tiers.
add_executable(placerec-bench-index index_bench.cc)
target_link_libraries(placerec-bench-index PRIVATE placerec_server_lib placerec_bench_support CLI11::CLI11)
target_compile_options(placerec-bench-index PRIVATE ${PLACEREC_WARNINGS})
