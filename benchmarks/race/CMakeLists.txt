# The moving-gate race simulator (issue 5), driven by `dyntraj race`. Two static libraries:
# dyntraj_race_sim (vehicle, controller, gates: Eigen only) and dyntraj_race (the race itself, the
# sweep and the outputs, on DynamicTrajectory). Neither needs Google Benchmark.
add_library(dyntraj_race_sim STATIC vehicle.cpp controller.cpp circuit.cpp)
target_include_directories(dyntraj_race_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dyntraj_race_sim PUBLIC Eigen3::Eigen)
target_compile_features(dyntraj_race_sim PUBLIC cxx_std_20)

add_library(dyntraj_race STATIC race.cpp sweep.cpp output.cpp)
target_link_libraries(dyntraj_race PUBLIC dyntraj_race_sim dyntraj::dyntraj Threads::Threads)
# `dyntraj race` draws its PNGs with this script (python3 + matplotlib), unless --no-plots.
target_compile_definitions(dyntraj_race PRIVATE
  DYNTRAJ_RACE_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_race.py")

foreach(target dyntraj_race_sim dyntraj_race)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  endif()
endforeach()

if(DYNTRAJ_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # Model tests need only the simulation parts; the race tests need the dynamic trajectory.
  foreach(name test_race_vehicle test_race_controller test_race_gates)
    add_executable(${name} tests/${name}.cpp)
    target_link_libraries(${name} PRIVATE dyntraj_race_sim GTest::gtest GTest::gtest_main)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS race)
  endforeach()
  add_executable(test_race_run tests/test_race_run.cpp)
  target_link_libraries(test_race_run PRIVATE dyntraj_race GTest::gtest GTest::gtest_main)
  gtest_discover_tests(test_race_run DISCOVERY_TIMEOUT 60 PROPERTIES LABELS race TIMEOUT 120)
endif()
