# Fuzz targets (tests/README.md "Fuzzing"). Each target's
# LLVMFuzzerTestOneInput is built
#  - always, with replay_main.cc, as fuzz_replay_<name>: ctest runs it over
#    corpus/<name>/ (label "fuzz"), so the seeds and every crash input found
#    so far replay as a regression test in the normal build;
#  - with PLACEREC_FUZZ (clang), also as the libFuzzer binary fuzz_<name>,
#    which scripts/fuzz.sh runs. `cmake --build B --target placerec_fuzzers`
#    builds them all.
if(PLACEREC_FUZZ)
  add_custom_target(placerec_fuzzers)
endif()

# placerec_add_fuzz_target(NAME SOURCE LIBS...)
function(placerec_add_fuzz_target name source)
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  add_executable(fuzz_replay_${name} ${source} replay_main.cc)
  target_link_libraries(fuzz_replay_${name} PRIVATE ${ARGN})
  target_compile_options(fuzz_replay_${name} PRIVATE ${PLACEREC_WARNINGS})
  add_test(NAME fuzz_replay_${name} COMMAND fuzz_replay_${name} ${corpus})
  set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS fuzz)
  if(PLACEREC_FUZZ)
    add_executable(fuzz_${name} ${source})
    target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
    target_compile_options(fuzz_${name} PRIVATE ${PLACEREC_WARNINGS})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(placerec_fuzzers fuzz_${name})
  endif()
endfunction()

placerec_add_fuzz_target(image_decode image_decode_fuzz.cc placerec_core)
placerec_add_fuzz_target(pipeline pipeline_fuzz.cc placerec_segmentation)
placerec_add_fuzz_target(sequence sequence_fuzz.cc placerec_core)
placerec_add_fuzz_target(request_validation request_validation_fuzz.cc placerec_server_lib)
placerec_add_fuzz_target(token_file token_file_fuzz.cc placerec_server_lib)
