add_library(placerec_server_test_support STATIC server_test_support.cc web_test_support.cc)
target_link_libraries(placerec_server_test_support PUBLIC placerec_test_support placerec_proto GTest::gtest
  PRIVATE placerec_segmentation placerec_places PkgConfig::HTTPLIB)
target_compile_options(placerec_server_test_support PRIVATE ${PLACEREC_WARNINGS})

# Real placerec-server processes on 127.0.0.1 (tests/server_process.h).
placerec_add_test(service_test SOURCES service_test.cc LABEL server
  LIBS placerec_server_test_support placerec_segmentation placerec_places)
placerec_add_test(restart_test SOURCES restart_test.cc LABEL server LIBS placerec_server_test_support)
placerec_add_test(rehearsal_test SOURCES rehearsal_test.cc LABEL server LIBS placerec_server_test_support)
placerec_add_test(retention_test SOURCES retention_test.cc LABEL server LIBS placerec_server_test_support)
placerec_add_test(bad_input_test SOURCES bad_input_test.cc LABEL server LIBS placerec_server_test_support)
placerec_add_test(overload_test SOURCES overload_test.cc LABEL server LIBS placerec_server_test_support)
# Issue 17: hostile and careless clients, bounded (ctest -L abuse; a few seconds each).
placerec_add_test(frame_cost_test SOURCES frame_cost_test.cc LABEL abuse LIBS placerec_server_test_support)
placerec_add_test(robot_caps_test SOURCES robot_caps_test.cc LABEL abuse LIBS placerec_server_test_support)
placerec_add_test(connection_abuse_test SOURCES connection_abuse_test.cc LABEL abuse LIBS placerec_server_test_support)
target_compile_definitions(connection_abuse_test PRIVATE PLACEREC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
foreach(t service_test restart_test rehearsal_test retention_test bad_input_test overload_test frame_cost_test robot_caps_test connection_abuse_test)
  add_dependencies(${t} placerec-server)
endforeach()

# The per-robot rate cap's token bucket, without a clock.
placerec_add_test(token_bucket_test SOURCES token_bucket_test.cc LIBS placerec_server_lib)

# Tokens and roles (server/auth.h), without a server.
placerec_add_test(auth_test SOURCES auth_test.cc LIBS placerec_server_lib)

# TLS, mTLS and the token roles against a real server (certificates made with openssl).
placerec_add_test(security_test SOURCES security_test.cc LABEL server
  LIBS placerec_server_test_support placerec_server_lib placerec_health_proto)
add_dependencies(security_test placerec-server)
# Issue 7's kill test: SIGKILL and restart 20 times while robots stream.
placerec_add_test(kill_test SOURCES kill_test.cc LABEL server
  LIBS placerec_server_test_support placerec_segmentation placerec_places)
add_dependencies(kill_test placerec-server)
placerec_add_test(observability_test SOURCES observability_test.cc LABEL server
  LIBS placerec_server_test_support placerec_health_proto)
add_dependencies(observability_test placerec-server)
# The frame path without gRPC, in one process (what TSan checks of the server's threads).
placerec_add_test(frame_processor_test SOURCES frame_processor_test.cc LABEL server
  LIBS placerec_server_lib placerec_storage_test_support)

# The web view's request checks, JSON and listen address, without a server.
placerec_add_test(web_request_test SOURCES web_request_test.cc LIBS placerec_server_lib protobuf::libprotobuf)
# The web view over HTTP against a real server: the JSON against the gRPC
# answers, bad input, tokens and roles, TLS and mTLS.
placerec_add_test(web_test SOURCES web_test.cc ../clients/json_lines.cc LABEL server
  LIBS placerec_server_test_support PkgConfig::HTTPLIB protobuf::libprotobuf)
add_dependencies(web_test placerec-server)

# The two tiers (server/README.md "Two tiers"): an index server with a pool
# of extractor processes, extractors killed while robots stream, and an
# in-test extractor answering malformed descriptions.
placerec_add_test(extractor_test SOURCES extractor_test.cc LABEL server
  LIBS placerec_server_test_support placerec_segmentation placerec_places)
placerec_add_test(hostile_extractor_test SOURCES hostile_extractor_test.cc LABEL server
  LIBS placerec_server_test_support placerec_server_lib)
add_dependencies(extractor_test placerec-server)
add_dependencies(hostile_extractor_test placerec-server)
# The two tiers without a server: the roles' options, and an extractor's answer over the wire.
placerec_add_test(server_options_test SOURCES server_options_test.cc LIBS placerec_server_lib placerec_server_test_support)
placerec_add_test(convert_test SOURCES convert_test.cc LIBS placerec_server_lib placerec_server_test_support)

# Maps as the partition (server/README.md "Maps"): the naming rules without a
# server, then two maps in one server and two index servers behind Debian's
# nginx (docker/nginx/maps.conf.template), each map's frames kept apart.
placerec_add_test(maps_test SOURCES maps_test.cc LIBS placerec_server_lib)
placerec_add_test(map_partition_test SOURCES map_partition_test.cc LABEL server LIBS placerec_server_test_support)
target_compile_definitions(map_partition_test PRIVATE PLACEREC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(map_partition_test placerec-server)
