# The modules' dependency direction (architecture.md, core/README.md), checked
# on every #include of the sources: a module may include only the modules
# listed for it, so nothing reaches up or sideways. ctest runs it as
# layering_test:
#
#   cmake -DSOURCE_DIR=. -P tests/layering_test.cmake
#
# A file's module is its folder (core/places/place_database.h is in
# core/places, core/status.h in core); clients/load is part of clients and
# the generated wire APIs (placerec/v1/..., grpc/health/v1/...) are proto.
cmake_minimum_required(VERSION 3.25)

set(allowed_core "core")
set(allowed_core/segmentation "core;core/segmentation")
set(allowed_core/places "core;core/places")
set(allowed_core/flags "core;core/segmentation;core/places;core/flags")
set(allowed_storage "core;core/places;storage")
set(allowed_server "core;core/segmentation;core/places;core/flags;storage;proto;server")
set(allowed_clients "core;core/segmentation;core/places;core/flags;proto;clients")

# Libraries a module must not include (style.md habit 1: core knows no gRPC,
# protobuf or SQLite; only storage includes sqlite3.h).
set(forbidden_core "grpc|grpcpp|google/protobuf|sqlite3")
set(forbidden_storage "grpc|grpcpp|google/protobuf")
set(forbidden_server "sqlite3")
set(forbidden_clients "sqlite3")

if(NOT SOURCE_DIR)
  message(FATAL_ERROR "layering: pass -DSOURCE_DIR=<the checkout>")
endif()
get_filename_component(SOURCE_DIR "${SOURCE_DIR}" ABSOLUTE)

# The module of a folder of the checkout, or of an included header's folder.
function(module_of folder out)
  if(folder MATCHES "^clients(/|$)")
    set(folder clients)
  elseif(folder MATCHES "^(placerec|grpc/health)/v1")
    set(folder proto)
  endif()
  set(${out} ${folder} PARENT_SCOPE)
endfunction()

set(violations "")
file(GLOB_RECURSE sources RELATIVE ${SOURCE_DIR}
     ${SOURCE_DIR}/core/*.h ${SOURCE_DIR}/core/*.cc ${SOURCE_DIR}/storage/*.h ${SOURCE_DIR}/storage/*.cc
     ${SOURCE_DIR}/server/*.h ${SOURCE_DIR}/server/*.cc ${SOURCE_DIR}/clients/*.h ${SOURCE_DIR}/clients/*.cc)
foreach(source ${sources})
  get_filename_component(folder ${source} DIRECTORY)
  module_of(${folder} module)
  if(NOT DEFINED allowed_${module})
    list(APPEND violations "${source}: folder ${folder} is no module of this check; add it above")
    continue()
  endif()
  string(REGEX MATCH "^[a-z]+" top ${module})
  file(STRINGS ${SOURCE_DIR}/${source} includes REGEX "^#include [<\"]")
  foreach(line ${includes})
    string(REGEX REPLACE "^#include [<\"]([^>\"]+)[>\"].*" "\\1" header "${line}")
    if(DEFINED forbidden_${top} AND header MATCHES "^(${forbidden_${top}})[./]")
      list(APPEND violations "${source}: ${header} (${top} must not include it)")
    endif()
    if(line MATCHES "^#include \"")
      get_filename_component(header_folder ${header} DIRECTORY)
      module_of("${header_folder}" included)
      if(NOT included IN_LIST allowed_${module})
        string(REPLACE ";" ", " may "${allowed_${module}}")
        list(APPEND violations "${source}: ${header} (${module} may include only ${may})")
      endif()
    endif()
  endforeach()
endforeach()

list(LENGTH violations count)
if(count GREATER 0)
  list(JOIN violations "\n  " text)
  message(FATAL_ERROR "layering: ${count} include(s) against the dependency direction:\n  ${text}")
endif()
list(LENGTH sources checked)
message(STATUS "layering: the includes of ${checked} files of core, storage, server and clients point inward")
