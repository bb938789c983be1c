# The deployment files without Docker or Kubernetes (docker/compose.yaml,
# docker/k8s/): every flag against the binaries' --help, probes, services,
# routes, nginx -t (check_manifests.py; python3-yaml).
add_test(NAME deployment_manifests_test
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_manifests.py ${CMAKE_SOURCE_DIR}
                 $<TARGET_FILE_DIR:placerec-server>)
set_tests_properties(deployment_manifests_test PROPERTIES LABELS server)

# The compose deployment under podman (scripts/compose_test.sh): 20-40 min,
# as it builds the image, so only when asked for at configure time and
# under its own label, never in the default run:
#   cmake -DPLACEREC_CONTAINER_TESTS=ON build && ctest --test-dir build -L containers
option(PLACEREC_CONTAINER_TESTS "Register compose_test (podman; builds the images)" OFF)
if(PLACEREC_CONTAINER_TESTS)
  add_test(NAME compose_test COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/compose_test.sh)
  set_tests_properties(compose_test PROPERTIES LABELS containers SKIP_RETURN_CODE 77 TIMEOUT 3600
    ENVIRONMENT "BIN=$<TARGET_FILE_DIR:placerec-server>;PLACEREC_DATA_DEFAULT=${PLACEREC_DATA_DIR}")
endif()
