# Benchmarks: run by hand, never by ctest (figures, not pass/fail).
add_executable(placerec-bench-pipeline pipeline_bench.cc)
target_link_libraries(placerec-bench-pipeline PRIVATE placerec_cli_support)
target_compile_options(placerec-bench-pipeline PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec-bench-scale scale_bench.cc)
target_link_libraries(placerec-bench-scale PRIVATE placerec_cli_support)
target_compile_options(placerec-bench-scale PRIVATE ${PLACEREC_WARNINGS})
