# Storage tests on real SQLite files in temporary folders (label "storage",
# part of the default run). The crash test runs placerec-store-crash-child
# and kills it.
add_library(placerec_storage_test_support STATIC store_test_support.cc)
target_link_libraries(placerec_storage_test_support PUBLIC placerec_test_support placerec_storage placerec_segmentation)
target_compile_options(placerec_storage_test_support PRIVATE ${PLACEREC_WARNINGS})

add_executable(placerec-store-crash-child store_crash_child.cc)
target_link_libraries(placerec-store-crash-child PRIVATE placerec_storage)
target_compile_options(placerec-store-crash-child PRIVATE ${PLACEREC_WARNINGS})

placerec_add_test(storage_test
  SOURCES schema_test.cc descriptor_file_test.cc sqlite_store_test.cc sqlite_store_writer_test.cc rebuild_test.cc retention_test.cc concurrency_test.cc full_disk_test.cc crash_test.cc
  LABEL storage
  LIBS placerec_storage_test_support SQLite::SQLite3)
target_compile_definitions(storage_test PRIVATE
  PLACEREC_STORE_CRASH_CHILD="$<TARGET_FILE:placerec-store-crash-child>")
add_dependencies(storage_test placerec-store-crash-child)
