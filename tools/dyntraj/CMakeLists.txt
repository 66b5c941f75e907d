# The `dyntraj` command-line program (JSON in, JSON out; contract in docs/cli.md). JSON support is
# the tool's own dependency: the library target never links nlohmann_json.
find_package(nlohmann_json 3 REQUIRED)

# Strict JSON input and race scenario files: also for other front ends of the simulator.
add_library(dyntraj_cli_input STATIC json_input.cpp scenario_input.cpp)
target_include_directories(dyntraj_cli_input PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dyntraj_cli_input PUBLIC dyntraj::sim nlohmann_json::nlohmann_json)
set_target_properties(dyntraj_cli_input PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_executable(dyntraj_cli main.cpp solve_command.cpp replay_command.cpp race_command.cpp)
set_target_properties(dyntraj_cli PROPERTIES OUTPUT_NAME dyntraj)
target_link_libraries(dyntraj_cli PRIVATE dyntraj::dyntraj dyntraj_cli_input)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(dyntraj_cli PRIVATE -Wall -Wextra -Wpedantic)
  target_compile_options(dyntraj_cli_input PRIVATE -Wall -Wextra -Wpedantic)
endif()
# `dyntraj race` finds its plot script next to itself (sim/output.cpp, find_plot_script).
add_custom_command(TARGET dyntraj_cli POST_BUILD
                   COMMAND ${CMAKE_COMMAND} -E copy_if_different ${DYNTRAJ_PLOT_SCRIPT}
                           $<TARGET_FILE_DIR:dyntraj_cli>/plot_race.py)
