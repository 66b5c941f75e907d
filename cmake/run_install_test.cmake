# Driver of the install_consumer test; run as
#   cmake -DDYNTRAJ_BINARY_DIR=… -DCONSUMER_SOURCE_DIR=… -DWORK_DIR=… -DCONFIG=…
#         [-DGENERATOR=… -DMAKE_PROGRAM=… -DCXX_COMPILER=… -DCXX_FLAGS=…] -P run_install_test.cmake
# 1. cmake --install the (already built) tree into WORK_DIR/prefix, from scratch;
# 2. check the installed headers and package files never mention nlohmann (a tool/test dependency);
# 3. configure CONSUMER_SOURCE_DIR with only that prefix on CMAKE_PREFIX_PATH, check dyntraj came
#    from the prefix and no nlohmann_json was looked up, build it, run it.
# Compiler and flags are passed through so sanitizer builds link the consumer with the same runtime.
cmake_minimum_required(VERSION 3.25)

foreach(required DYNTRAJ_BINARY_DIR CONSUMER_SOURCE_DIR WORK_DIR)
  if(NOT DEFINED ${required} OR "${${required}}" STREQUAL "")
    message(FATAL_ERROR "run_install_test.cmake: -D${required}=… is required")
  endif()
endforeach()
if(NOT CONFIG)
  set(CONFIG Release)
endif()

set(prefix ${WORK_DIR}/prefix)
set(consumer_build ${WORK_DIR}/consumer-build)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(run step)
  message(STATUS "install_consumer: ${step}")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "install_consumer: ${step} failed (${status}): ${ARGN}")
  endif()
endfunction()

run("install into ${prefix}" ${CMAKE_COMMAND} --install ${DYNTRAJ_BINARY_DIR} --prefix ${prefix} --config ${CONFIG})

file(GLOB_RECURSE package_files ${prefix}/lib*/cmake/*)
file(GLOB_RECURSE header_files ${prefix}/include/*)
if(NOT package_files)
  message(FATAL_ERROR "install_consumer: no CMake package files were installed under ${prefix}/lib*/cmake")
endif()
foreach(file IN LISTS package_files header_files)
  file(STRINGS ${file} mentions REGEX "nlohmann")
  if(mentions)
    message(FATAL_ERROR "install_consumer: ${file} mentions nlohmann, which only the tool and tests "
                        "may use:\n${mentions}")
  endif()
endforeach()

set(configure_args -S ${CONSUMER_SOURCE_DIR} -B ${consumer_build} -DCMAKE_PREFIX_PATH=${prefix}
    -DCMAKE_BUILD_TYPE=${CONFIG} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
if(GENERATOR)
  list(APPEND configure_args -G ${GENERATOR})
endif()
if(MAKE_PROGRAM)
  list(APPEND configure_args -DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM})
endif()
if(CXX_COMPILER)
  list(APPEND configure_args -DCMAKE_CXX_COMPILER=${CXX_COMPILER})
endif()
list(APPEND configure_args "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}")
run("configure the consumer" ${CMAKE_COMMAND} ${configure_args})

file(STRINGS ${consumer_build}/CMakeCache.txt dyntraj_dir REGEX "^dyntraj_DIR:")
string(REGEX REPLACE "^[^=]*=" "" dyntraj_dir "${dyntraj_dir}")
file(REAL_PATH "${dyntraj_dir}" dyntraj_dir)
file(REAL_PATH "${prefix}" real_prefix)
string(FIND "${dyntraj_dir}/" "${real_prefix}/" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "install_consumer: the consumer found dyntraj in '${dyntraj_dir}', not in ${prefix}")
endif()
file(STRINGS ${consumer_build}/CMakeCache.txt json_lookups REGEX "^nlohmann_json_DIR:")
if(json_lookups)
  message(FATAL_ERROR "install_consumer: find_package(dyntraj) looked for nlohmann_json: ${json_lookups}")
endif()

run("build the consumer" ${CMAKE_COMMAND} --build ${consumer_build} --config ${CONFIG})

find_program(consumer NAMES consumer PATHS ${consumer_build} ${consumer_build}/${CONFIG} NO_DEFAULT_PATH
             NO_CACHE)
if(NOT consumer)
  message(FATAL_ERROR "install_consumer: the consumer program was not built in ${consumer_build}")
endif()
run("run the consumer" ${consumer})
