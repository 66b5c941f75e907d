# The race simulator behind `dyntraj race`: a quadrotor rigid-body model, its SE(3) controller, the
# gate track, the racer's perception, one race flown on a DynamicTrajectory, the sweep and its
# outputs. One static library, dyntraj_sim, on the core library only (no JSON, no Google Benchmark).
add_library(dyntraj_sim STATIC vehicle.cpp controller.cpp track.cpp heading.cpp camera.cpp
            perception.cpp race.cpp race_check.cpp sweep.cpp output.cpp results_tables.cpp)
add_library(dyntraj::sim ALIAS dyntraj_sim)
target_include_directories(dyntraj_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dyntraj_sim PUBLIC dyntraj::dyntraj Eigen3::Eigen Threads::Threads)
target_compile_features(dyntraj_sim PUBLIC cxx_std_20)
set_target_properties(dyntraj_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(dyntraj_sim PRIVATE -Wall -Wextra -Wpedantic)
endif()

# The plot script travels with the program that runs it: copied next to the built `dyntraj` by
# tools/dyntraj, installed to <prefix>/share/dyntraj (see output.cpp, find_plot_script).
set(DYNTRAJ_PLOT_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/plot_race.py CACHE INTERNAL "race plot script")

if(DYNTRAJ_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.cpp)
  # Tests named test_scenario_* read scenario files: they need the JSON front end of tools/dyntraj.
  foreach(source ${sources})
    get_filename_component(stem ${source} NAME_WE)
    set(name sim_${stem})
    if(stem MATCHES "^test_scenario_" AND NOT DYNTRAJ_BUILD_TOOLS)
      continue()
    endif()
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE dyntraj_sim GTest::gtest GTest::gtest_main)
    if(stem MATCHES "^test_scenario_")
      target_link_libraries(${name} PRIVATE dyntraj_cli_input)
      target_compile_definitions(${name} PRIVATE DYNTRAJ_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS sim TIMEOUT 120)
  endforeach()
  # The plots (plot_race.py) on short races of the built `dyntraj`, with the interpreter the program
  # runs them with (output.cpp, make_plots); skipped (exit code 77) without matplotlib.
  if(DYNTRAJ_BUILD_TOOLS)
    if(EXISTS /usr/bin/python3)
      set(sim_plot_python /usr/bin/python3)
    else()
      find_package(Python3 COMPONENTS Interpreter REQUIRED)
      set(sim_plot_python ${Python3_EXECUTABLE})
    endif()
    add_test(NAME sim_plot_race
             COMMAND ${sim_plot_python} ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_plot_race.py
                     $<TARGET_FILE:dyntraj_cli>)
    set_tests_properties(sim_plot_race PROPERTIES
                         LABELS sim TIMEOUT 300 SKIP_RETURN_CODE 77
                         ENVIRONMENT "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
  endif()
endif()
