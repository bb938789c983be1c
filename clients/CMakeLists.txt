# Shared by the placerec CLI and the offline benchmarks: flags and drawing.
add_library(placerec_cli_support STATIC
  pipeline_flags.cc
  database_flags.cc
  overlay.cc
  json_writer.cc
)
target_link_libraries(placerec_cli_support PUBLIC placerec_core CLI11::CLI11)
target_compile_options(placerec_cli_support PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec
  placerec_main.cc
  segment_command.cc
  eval_command.cc
  fig6_plot.cc
  progress_bar.cc
)
target_link_libraries(placerec PRIVATE placerec_cli_support spdlog::spdlog)
target_compile_options(placerec PRIVATE ${PLACEREC_WARNINGS})
