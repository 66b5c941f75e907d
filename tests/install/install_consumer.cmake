# install_consumer: installs this build tree into a fresh prefix, builds examples/consumer against
# it with find_package(dyntraj) and runs it (driver: cmake/run_install_test.cmake). Fails if the
# exported package is broken, leaks a test/tool dependency (nlohmann-json), or misses a waypoint.
if(DYNTRAJ_INSTALL)
  add_test(NAME install_consumer
           COMMAND ${CMAKE_COMMAND}
                   -DDYNTRAJ_BINARY_DIR=${PROJECT_BINARY_DIR}
                   -DCONSUMER_SOURCE_DIR=${PROJECT_SOURCE_DIR}/examples/consumer
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
                   -DCONFIG=$<CONFIG>
                   "-DGENERATOR=${CMAKE_GENERATOR}"
                   -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}
                   -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                   "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}"
                   -P ${PROJECT_SOURCE_DIR}/cmake/run_install_test.cmake)
  set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 600)
endif()
