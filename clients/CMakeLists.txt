# Shared by the placerec subcommands and placerec-load: drawing and JSON.
add_library(placerec_cli_support STATIC
  overlay.cc
  json_writer.cc
)
target_link_libraries(placerec_cli_support PUBLIC placerec_core)
target_compile_options(placerec_cli_support PRIVATE ${PLACEREC_WARNINGS})

# Shared by the networked subcommands and placerec-load: the connection flags
# and channel, the StreamFrames reactor, and the JSON/text forms of the wire
# messages.
add_library(placerec_client_support STATIC
  grpc_client.cc
  frame_stream.cc
  file_io.cc
  interrupt.cc
  loop_listing.cc
  proto_output.cc
  time_text.cc
)
target_link_libraries(placerec_client_support PUBLIC placerec_proto placerec_health_proto placerec_cli_support CLI11::CLI11)
target_compile_options(placerec_client_support PRIVATE ${PLACEREC_WARNINGS})

# The plots eval draws (clients/line_plot.h and the figures made with it),
# apart so that their tests link them without the subcommands.
add_library(placerec_plot_support STATIC
  line_plot.cc
  fig6_plot.cc
  pr_curve_plot.cc
)
target_link_libraries(placerec_plot_support PUBLIC placerec_client_support)
target_compile_options(placerec_plot_support PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec
  placerec_main.cc
  segment_command.cc
  eval_command.cc
  eval_inputs.cc
  eval_detectors.cc
  eval_ledger.cc
  eval_report.cc
  eval_fig6.cc
  progress_bar.cc
  submit_command.cc
  submit_report.cc
  query_command.cc
  loops_command.cc
  stats_command.cc
  scene_command.cc
  forget_command.cc
  show_loop_command.cc
  loop_drawing.cc
  health_command.cc
)
target_link_libraries(placerec PRIVATE placerec_plot_support placerec_client_support placerec_cli_support placerec_flags
  spdlog::spdlog)
target_compile_options(placerec PRIVATE ${PLACEREC_WARNINGS})

# placerec-load: the load generator (clients/load/).
add_library(placerec_load_support STATIC
  load/load_options.cc
  load/load_tally.cc
  load/robot_load.cc
  load/load_report.cc
)
target_link_libraries(placerec_load_support PUBLIC placerec_client_support)
target_compile_options(placerec_load_support PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec-load load/load_main.cc)
target_link_libraries(placerec-load PRIVATE placerec_load_support)
target_compile_options(placerec-load PRIVATE ${PLACEREC_WARNINGS})
