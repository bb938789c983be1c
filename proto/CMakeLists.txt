# The wire API, generated into a static library of its own (build-notes.md):
# placerec_proto for placerec.v1, placerec_health_proto for clients that
# check grpc.health.v1 (the server gets the health service from libgrpc++).

# placerec_grpc_library(TARGET PROTO_ROOT PROTO_REL): protoc + the gRPC plugin
# on one .proto, the four generated files compiled into TARGET.
function(placerec_grpc_library target proto_root proto_rel)
  get_filename_component(stem ${proto_rel} NAME_WE)
  get_filename_component(rel_dir ${proto_rel} DIRECTORY)
  set(out_dir ${CMAKE_BINARY_DIR}/generated)
  set(generated
    ${out_dir}/${rel_dir}/${stem}.pb.cc ${out_dir}/${rel_dir}/${stem}.pb.h
    ${out_dir}/${rel_dir}/${stem}.grpc.pb.cc ${out_dir}/${rel_dir}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${generated}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
    COMMAND protobuf::protoc
      --proto_path=${proto_root}
      --cpp_out=${out_dir}
      --grpc_out=${out_dir}
      --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
      ${proto_root}/${proto_rel}
    DEPENDS ${proto_root}/${proto_rel} protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc ${proto_rel}")
  add_library(${target} STATIC ${generated})
  target_include_directories(${target} SYSTEM PUBLIC ${out_dir})
  target_link_libraries(${target} PUBLIC protobuf::libprotobuf gRPC::grpc++)
endfunction()

placerec_grpc_library(placerec_proto ${CMAKE_CURRENT_SOURCE_DIR} placerec/v1/placerec.proto)

find_file(PLACEREC_HEALTH_PROTO grpc/health/v1/health.proto PATHS /usr/share/grpc-proto NO_DEFAULT_PATH REQUIRED)
placerec_grpc_library(placerec_health_proto /usr/share/grpc-proto grpc/health/v1/health.proto)
