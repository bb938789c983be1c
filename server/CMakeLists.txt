# server/: thin gRPC glue around core and storage (architecture.md).
# The web view's HTTP: Debian's cpp-httplib, built with OpenSSL (pkg-config only).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

# The page's files compiled in (server/web_assets.h).
set(web_sources ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html ${CMAKE_CURRENT_SOURCE_DIR}/web/app.js
                ${CMAKE_CURRENT_SOURCE_DIR}/web/app.css)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets_data.cc
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets_data.cc -P ${CMAKE_CURRENT_SOURCE_DIR}/web/embed_assets.cmake
  DEPENDS ${web_sources} ${CMAKE_CURRENT_SOURCE_DIR}/web/embed_assets.cmake
  COMMENT "Embedding the web view's page")

add_library(placerec_server_lib STATIC
  server_options.cc
  maps.cc
  index_map.cc
  validation.cc
  auth.cc
  convert.cc
  frame_processor.cc
  scene_extractor.cc
  remote_extractor.cc
  extraction_pool.cc
  extractor_service.cc
  extractor_server.cc
  serving.cc
  token_bucket.cc
  connection_limits.cc
  loop_feed.cc
  metrics.cc
  credentials.cc
  service.cc
  stream_frames_reactor.cc
  watch_loops_reactor.cc
  server_stats.cc
  web_request.cc
  web_json.cc
  web_assets.cc
  ${CMAKE_CURRENT_BINARY_DIR}/web_assets_data.cc
  web_routes.cc
  web_server.cc
)
target_link_libraries(placerec_server_lib
  PUBLIC placerec_segmentation placerec_places placerec_storage placerec_proto gRPC::grpc++ prometheus-cpp::core
         prometheus-cpp::pull spdlog::spdlog
  PRIVATE placerec_flags PkgConfig::HTTPLIB)
target_compile_definitions(placerec_server_lib PUBLIC PLACEREC_VERSION="${PROJECT_VERSION}")
target_compile_options(placerec_server_lib PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec-server main.cc)
target_link_libraries(placerec-server PRIVATE placerec_server_lib gRPC::grpc++_reflection)
target_compile_options(placerec-server PRIVATE ${PLACEREC_WARNINGS})
