# The `dyntraj` command-line program (JSON in, JSON out; contract in DESIGN.md). JSON support is
# the tool's own dependency: the library target never links nlohmann_json.
find_package(nlohmann_json 3 REQUIRED)

add_executable(dyntraj_cli main.cpp json_input.cpp solve_command.cpp replay_command.cpp race_command.cpp)
set_target_properties(dyntraj_cli PROPERTIES OUTPUT_NAME dyntraj)
target_link_libraries(dyntraj_cli PRIVATE dyntraj::dyntraj nlohmann_json::nlohmann_json)
# `dyntraj race`: the race simulator library (benchmarks/race/, added before tools/).
target_link_libraries(dyntraj_cli PRIVATE dyntraj_race)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(dyntraj_cli PRIVATE -Wall -Wextra -Wpedantic)
endif()

if(DYNTRAJ_BUILD_TESTS)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)

  # Our own tests of the command-line contract: inside the repository, so a clean clone runs them.
  add_test(NAME cli_solve
           COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tests/cli/test_cli.py
                   $<TARGET_FILE:dyntraj_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_solve PROPERTIES LABELS cli TIMEOUT 300)

  # The shared contract checker lives beside the repository, not in it: use it when it is there.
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
endif()
