# libFuzzer targets (clang only; `cmake --preset fuzz`, run them with scripts/fuzz.sh). Every
# tests/fuzz/fuzz_NAME.cpp is one target; its committed seed corpus is tests/fuzz/corpus/NAME/ and
# an optional dictionary tests/fuzz/NAME.dict. The preset builds the library with
# -fsanitize=fuzzer-no-link,address,undefined; the targets add the libFuzzer driver here.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "DYNTRAJ_BUILD_FUZZERS needs clang (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}; "
                      "use `cmake --preset fuzz`")
endif()
find_package(nlohmann_json 3 REQUIRED)

# The command-line program's parsing and solving code, without its main(), so a target can call a
# subcommand in-process on a buffer.
set(cli_dir ${PROJECT_SOURCE_DIR}/tools/dyntraj)
add_library(dyntraj_fuzz_cli STATIC ${cli_dir}/json_input.cpp ${cli_dir}/solve_command.cpp
                                    ${cli_dir}/replay_command.cpp)
target_include_directories(dyntraj_fuzz_cli PUBLIC ${cli_dir})
target_link_libraries(dyntraj_fuzz_cli PUBLIC dyntraj::dyntraj nlohmann_json::nlohmann_json)
target_compile_options(dyntraj_fuzz_cli PRIVATE -fsanitize=fuzzer-no-link)

enable_testing()
file(GLOB DYNTRAJ_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(source ${DYNTRAJ_FUZZ_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" corpus ${name})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE dyntraj_fuzz_cli)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer -Wall -Wextra -Wpedantic)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  # Replays the committed corpus once (no mutation), a regression test of every saved input:
  # `ctest --test-dir build/fuzz/tests/fuzz`.
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
    add_test(NAME ${name}_corpus COMMAND ${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
    set_tests_properties(${name}_corpus PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
endforeach()
