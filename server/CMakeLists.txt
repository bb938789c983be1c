# server/: thin gRPC glue around core and storage (architecture.md).
add_library(placerec_server_lib STATIC
  server_options.cc
  validation.cc
  auth.cc
  convert.cc
  frame_processor.cc
  loop_feed.cc
  metrics.cc
  credentials.cc
  service.cc
  stream_frames_reactor.cc
  watch_loops_reactor.cc
)
target_link_libraries(placerec_server_lib
  PUBLIC placerec_segmentation placerec_places placerec_storage placerec_proto gRPC::grpc++ prometheus-cpp::core
         prometheus-cpp::pull spdlog::spdlog
  PRIVATE placerec_flags)
target_compile_definitions(placerec_server_lib PUBLIC PLACEREC_VERSION="${PROJECT_VERSION}")
target_compile_options(placerec_server_lib PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec-server main.cc)
target_link_libraries(placerec-server PRIVATE placerec_server_lib gRPC::grpc++_reflection)
target_compile_options(placerec-server PRIVATE ${PLACEREC_WARNINGS})
