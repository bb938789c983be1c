find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# placerec_add_test(NAME SOURCES... [LABEL l] [LIBS libs...]): one GoogleTest
# binary, its tests discovered into ctest with PLACEREC_DATA pointing at the
# shared photos. One label per binary (default "unit"): gtest_discover_tests
# flattens its PROPERTIES, so a list value would not survive.
function(placerec_add_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE placerec_test_support ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_options(${name} PRIVATE ${PLACEREC_WARNINGS})
  if(NOT ARG_LABEL)
    set(ARG_LABEL unit)
  endif()
  set_property(GLOBAL APPEND PROPERTY PLACEREC_TESTS_${ARG_LABEL} ${name})
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "PLACEREC_DATA_DEFAULT=${PLACEREC_DATA_DIR}" LABELS ${ARG_LABEL})
endfunction()

add_library(placerec_test_support STATIC test_data.cc server_process.cc nginx_process.cc test_certificates.cc
                                          test_frames.cc process_memory_view.cc)
target_include_directories(placerec_test_support PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(placerec_test_support PUBLIC placerec_core GTest::gtest)
target_compile_options(placerec_test_support PRIVATE ${PLACEREC_WARNINGS})

# The dependency direction of the modules, on every #include (layering_test.cmake).
add_test(NAME layering_test COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -P
         ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.cmake)
set_tests_properties(layering_test PROPERTIES LABELS unit)

add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(server)
add_subdirectory(clients)
add_subdirectory(web)
add_subdirectory(docker)
add_subdirectory(bench)
add_subdirectory(fuzz)

# placerec_unit_tests: every test binary labelled "unit", what
# scripts/sanitize.sh address builds (and CI runs) without the rest.
get_property(placerec_unit_test_targets GLOBAL PROPERTY PLACEREC_TESTS_unit)
add_custom_target(placerec_unit_tests DEPENDS ${placerec_unit_test_targets})
