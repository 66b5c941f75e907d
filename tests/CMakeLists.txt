find_package(GTest REQUIRED)
include(GoogleTest)

# Every <group>/test_*.cpp is its own test program (core/, modifiers/, dynamic/); its TESTs become
# ctest tests labelled with the group. support/ holds the fixtures and oracles they share.
foreach(group core modifiers dynamic)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${group}/test_*.cpp)
  foreach(source ${sources})
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source})
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    target_link_libraries(${name} PRIVATE dyntraj::dyntraj GTest::gtest GTest::gtest_main)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    # test_concurrency carries the label CI's ThreadSanitizer stage selects. One label only:
    # gtest_discover_tests writes PROPERTIES unquoted, so a list "unit;concurrency" would become
    # LABELS unit plus a stray property named concurrency, and the TSan stage would select nothing.
    set(label ${group})
    if(name STREQUAL "test_concurrency")
      set(label concurrency)
    elseif(name STREQUAL "test_request_ledger")
      set(label ledger)  # also run under TSan
    endif()
    # test_flat_outputs also flies the race's rigid body (sim/) when the simulator is built.
    if(name STREQUAL "test_flat_outputs" AND TARGET dyntraj_sim)
      target_link_libraries(${name} PRIVATE dyntraj_sim)
      target_compile_definitions(${name} PRIVATE DYNTRAJ_TEST_WITH_SIM=1)
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
  endforeach()
endforeach()

# The install test (install/*.cmake): not a GoogleTest program.
file(GLOB DYNTRAJ_TEST_LISTFILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/install/*.cmake)
foreach(listfile ${DYNTRAJ_TEST_LISTFILES})
  include(${listfile})
endforeach()

# The documentation's examples, compiled and run.
add_subdirectory(docs)

# The command-line program's tests.
if(TARGET dyntraj_cli)
  add_subdirectory(cli)
endif()
