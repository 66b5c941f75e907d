# Every examples/NN_name.cpp is one small program showing one idea; with tests on, each also runs as
# the ctest test example_NN_name (it must finish in a second or two and exit 0).
# examples/consumer/ is a separate project built against an installed dyntraj (tests/install/install_consumer.cmake).
file(GLOB DYNTRAJ_EXAMPLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]_*.cpp)
foreach(source ${DYNTRAJ_EXAMPLE_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  set(target example_${name})
  add_executable(${target} ${source})
  target_link_libraries(${target} PRIVATE dyntraj::dyntraj)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  endif()
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12 flags every member a designated initializer leaves out (the optional derivatives of
    # a Waypoint); leaving them out is the point.
    target_compile_options(${target} PRIVATE -Wno-missing-field-initializers)
  endif()
  if(DYNTRAJ_BUILD_TESTS)
    # An example that writes files takes its output folder as argv[1] (the others ignore it).
    add_test(NAME ${target} COMMAND ${target} ${CMAKE_CURRENT_BINARY_DIR}/output/${name}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(${target} PROPERTIES LABELS example TIMEOUT 60)
  endif()
endforeach()
