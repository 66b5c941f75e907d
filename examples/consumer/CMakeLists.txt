# A downstream project: uses an installed dyntraj through its CMake package, nothing else.
# Built and run against a fresh install prefix by the ctest test install_consumer.
cmake_minimum_required(VERSION 3.25)
project(dyntraj_consumer LANGUAGES CXX)

find_package(dyntraj 0.1 CONFIG REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dyntraj::dyntraj)
