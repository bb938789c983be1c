# The client support code on its own: time parsing, the connection flags,
# the load generator's counts.
placerec_add_test(client_support_test
  SOURCES time_text_test.cc grpc_client_test.cc load/load_tally_test.cc
  LIBS placerec_load_support)

# The CLI and placerec-load run as child processes against real
# placerec-server processes on 127.0.0.1 (tests/server_process.h).
placerec_add_test(clients_test
  SOURCES cli_runner.cc json_lines.cc submit_inspect_test.cc submit_robots_test.cc cli_errors_test.cc load_test.cc
    cli_tls_test.cc eval_test.cc
  LABEL clients
  LIBS protobuf::libprotobuf opencv_imgcodecs)
add_dependencies(clients_test placerec placerec-load placerec-server)

# README.md's five-minute tour, run as written against a real server
# (scripts/tour.sh); skipped (exit 77) without the shared photos.
add_test(NAME tour_test COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/tour.sh)
set_tests_properties(tour_test PROPERTIES LABELS clients SKIP_RETURN_CODE 77 TIMEOUT 300
  ENVIRONMENT "BIN=$<TARGET_FILE_DIR:placerec>;PLACEREC_DATA_DEFAULT=${PLACEREC_DATA_DIR}")

# The plots eval draws, drawn in memory and written to the temporary folder.
placerec_add_test(plot_test
  SOURCES line_plot_test.cc pr_curve_plot_test.cc fig6_plot_test.cc
  LIBS placerec_plot_support opencv_imgcodecs)
