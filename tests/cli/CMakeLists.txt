# Tests of the `dyntraj` program: our own (tests/cli/test_cli.py, inside the repository, so a clean
# clone runs them) and, when it is beside the repository, the shared contract checker.
find_package(Python3 COMPONENTS Interpreter REQUIRED)

add_test(NAME cli_solve
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py
                 $<TARGET_FILE:dyntraj_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_solve PROPERTIES LABELS cli TIMEOUT 300)

set(DYNTRAJ_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "Folder holding tools/check_cli_contract.py (the shared command-line contract checker)")
get_filename_component(dyntraj_contract_checker "${DYNTRAJ_SHARED_DIR}/tools/check_cli_contract.py"
                       ABSOLUTE)
if(EXISTS "${dyntraj_contract_checker}")
  add_test(NAME cli_contract
           COMMAND Python3::Interpreter ${dyntraj_contract_checker} $<TARGET_FILE:dyntraj_cli>)
  set_tests_properties(cli_contract PROPERTIES LABELS cli TIMEOUT 300)
else()
  message(STATUS "dyntraj: ${dyntraj_contract_checker} not found, skipping the cli_contract test "
                 "(set DYNTRAJ_SHARED_DIR to enable it)")
endif()

add_test(NAME cli_docs
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_docs.py
                 $<TARGET_FILE:dyntraj_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_docs PROPERTIES LABELS cli TIMEOUT 120)

# Race scenario files: the parser and every shipped scenario (sim/scenarios/).
find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(test_scenario_files test_scenario_files.cpp)
target_link_libraries(test_scenario_files PRIVATE dyntraj_cli_input GTest::gtest GTest::gtest_main)
target_compile_definitions(test_scenario_files
                           PRIVATE DYNTRAJ_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/sim/scenarios")
gtest_discover_tests(test_scenario_files DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli TIMEOUT 300)

# Strict JSON from every command, and the race options' range checks.
add_test(NAME cli_outputs
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_outputs.py
                 $<TARGET_FILE:dyntraj_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_outputs PROPERTIES LABELS cli TIMEOUT 300)
