find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/test_*.cpp is its own test program; its TESTs become ctest tests.
file(GLOB DYNTRAJ_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source ${DYNTRAJ_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE dyntraj::dyntraj GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # test_concurrency carries the label CI's ThreadSanitizer stage selects. One label only:
  # gtest_discover_tests writes PROPERTIES unquoted, so a list "unit;concurrency" would become
  # LABELS unit plus a stray property named concurrency, and the TSan stage would select nothing.
  set(label unit)
  if(name STREQUAL "test_concurrency")
    set(label concurrency)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
endforeach()

# Extra tests that are not plain GoogleTest files live in their own listfiles.
file(GLOB DYNTRAJ_TEST_LISTFILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(listfile ${DYNTRAJ_TEST_LISTFILES})
  include(${listfile})
endforeach()
