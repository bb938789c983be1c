# The command-line binding (CLI11) of the pipeline's and the place database's
# options, shared by placerec-server and the placerec CLI: both depend on it,
# it depends on neither.
add_library(placerec_flags
  pipeline_flags.cc
  database_flags.cc
)
target_link_libraries(placerec_flags PUBLIC placerec_segmentation placerec_places CLI11::CLI11)
target_compile_options(placerec_flags PRIVATE ${PLACEREC_WARNINGS})
