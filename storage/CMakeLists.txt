# The durable mirror of the place database (storage/README.md). The only
# module that includes sqlite3.h.
add_library(placerec_storage
  sqlite_handle.cc
  sqlite_memory.cc
  schema.cc
  blob_codec.cc
  descriptor_file.cc
  no_room.cc
  frame_validation.cc
  frame_inserter.cc
  frame_writer.cc
  descriptor_space.cc
  scene_deleter.cc
  retention.cc
  operator_reads.cc
  decision_reader.cc
  read_pool.cc
  sqlite_store.cc
  rebuild.cc
)
target_link_libraries(placerec_storage
  PUBLIC placerec_places
  PRIVATE SQLite::SQLite3 spdlog::spdlog)
target_compile_options(placerec_storage PRIVATE ${PLACEREC_WARNINGS})
