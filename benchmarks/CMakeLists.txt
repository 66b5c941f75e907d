# Google Benchmark programs (Debian: libbenchmark-dev). Every benchmarks/bench_*.cpp is one
# executable; scripts/bench.sh builds them in Release and prints one Markdown table for all.
find_package(benchmark REQUIRED)

file(GLOB DYNTRAJ_BENCHMARK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source ${DYNTRAJ_BENCHMARK_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE dyntraj::dyntraj benchmark::benchmark_main)
  # Figures are only meaningful optimised: Release flags whatever the build type (a later -O3
  # overrides the configuration's level), Eigen's assertions off. No -march=native, so numbers
  # and binaries stay portable across machines.
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${name} PRIVATE -O3)
  endif()
  target_compile_definitions(${name} PRIVATE NDEBUG)
endforeach()

# Not a Google Benchmark (scripts/bench.sh runs every bench_*): prints duration and cost against ρ
# as a Markdown table (docs/time-allocation.md).
add_executable(rho_curve rho_curve.cpp)
target_link_libraries(rho_curve PRIVATE dyntraj::dyntraj)

# Not a Google Benchmark: allocate_times against an independent re-implementation of the time-only
# nonlinear optimisation of mav_trajectory_generation on the same circuits (docs/time-allocation.md).
add_executable(mav_comparison mav_comparison.cpp)
target_link_libraries(mav_comparison PRIVATE dyntraj::dyntraj ${DYNTRAJ_NLOPT_TARGET})

# Not a Google Benchmark, not in CI: one simulated hour of DynamicTrajectory at 1 kHz evaluate and
# 30 Hz modifications, per-block latency, counts and RSS (scripts/soak.sh; docs/reliability.md).
add_executable(soak soak.cpp)
target_link_libraries(soak PRIVATE dyntraj::dyntraj)

# Not a Google Benchmark: solver and allocate_times over extreme scales, counts and worst errors as a
# Markdown table (docs/reliability.md).
add_executable(robustness_sweep robustness_sweep.cpp)
target_link_libraries(robustness_sweep PRIVATE dyntraj::dyntraj)

# Not a Google Benchmark: allocate_times' duration against L/v_max + v_max/a_max on seeded
# rest-to-rest random walks, with the exact maxima and a dense check (docs/benchmarks.md).
add_executable(allocation_quality allocation_quality.cpp)
target_link_libraries(allocation_quality PRIVATE dyntraj::dyntraj)

# Not a Google Benchmark: duration and cost against TimeAllocationOptions::aggressiveness on the
# same walks (docs/time-allocation.md).
add_executable(aggressiveness_curve aggressiveness_curve.cpp)
target_link_libraries(aggressiveness_curve PRIVATE dyntraj::dyntraj)

# Not a Google Benchmark: allocate_times from a moving state sampled on a fresh plan against a
# converged optimisation of the same problem (docs/benchmarks.md).
add_executable(replan_quality replan_quality.cpp)
target_link_libraries(replan_quality PRIVATE dyntraj::dyntraj)

# Not a Google Benchmark, built only against a copy of the time-optimal point-mass planner of
# Teissing et al. (ctu-mrs/pmm_uav_planner, GPL; not shipped): its src/ compiled here with the same
# flags as dyntraj's side (-O3, no -march=native). dyntraj against it on seeded race courses and
# the shipped scenarios (scripts/pmm_table.py; docs/benchmarks.md).
set(DYNTRAJ_PMM_SOURCE "" CACHE PATH "Checkout of pmm_uav_planner: builds benchmarks/peers/pmm_courses")
if(DYNTRAJ_PMM_SOURCE)
  find_package(yaml-cpp REQUIRED)  # the peer's common.cpp reads its configuration with it
  find_package(nlohmann_json 3 REQUIRED)  # scenario files
  set(pmm_sources ${DYNTRAJ_PMM_SOURCE}/src/pmm_mg_trajectory3d.cpp
                  ${DYNTRAJ_PMM_SOURCE}/src/pmm_trajectory.cpp
                  ${DYNTRAJ_PMM_SOURCE}/src/pmm_trajectory3d.cpp ${DYNTRAJ_PMM_SOURCE}/src/common.cpp)
  add_library(pmm_peer STATIC ${pmm_sources})
  target_include_directories(pmm_peer SYSTEM PUBLIC ${DYNTRAJ_PMM_SOURCE}/include)
  target_link_libraries(pmm_peer PUBLIC Eigen3::Eigen yaml-cpp)
  target_compile_options(pmm_peer PRIVATE -O3 -w)
  target_compile_definitions(pmm_peer PRIVATE NDEBUG)
  add_executable(pmm_courses peers/pmm_courses.cpp)
  target_include_directories(pmm_courses PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(pmm_courses PRIVATE dyntraj::dyntraj pmm_peer nlohmann_json::nlohmann_json)
  target_compile_options(pmm_courses PRIVATE -O3)
  target_compile_definitions(pmm_courses PRIVATE NDEBUG)
endif()
