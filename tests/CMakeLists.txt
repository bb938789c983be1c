find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# placerec_add_test(NAME SOURCES... [LABELS l...] [LIBS libs...]): one GoogleTest
# binary, its tests discovered into ctest with PLACEREC_DATA pointing at the shared photos.
function(placerec_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LABELS;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE placerec_test_support ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_options(${name} PRIVATE ${PLACEREC_WARNINGS})
  set(labels unit ${ARG_LABELS})
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${labels}" ENVIRONMENT "PLACEREC_DATA_DEFAULT=${PLACEREC_DATA_DIR}")
endfunction()

add_library(placerec_test_support STATIC test_data.cc)
target_include_directories(placerec_test_support PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(placerec_test_support PUBLIC placerec_core GTest::gtest)
target_compile_options(placerec_test_support PRIVATE ${PLACEREC_WARNINGS})

add_subdirectory(core)
add_subdirectory(bench)
