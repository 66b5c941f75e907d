# The documentation's examples: every ```cpp block of README.md and docs/*.md compiled into one
# program and run (extract_cpp_blocks.py), and every command, input file and JSON example run
# through the built program (test_doc_blocks.py). Python blocks: python/tests/test_docs.py.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
file(GLOB dyntraj_doc_pages CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/*.md)
set(dyntraj_doc_snippets ${CMAKE_CURRENT_BINARY_DIR}/doc_snippets.cpp)
add_custom_command(
  OUTPUT ${dyntraj_doc_snippets}
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/extract_cpp_blocks.py ${PROJECT_SOURCE_DIR}
          ${dyntraj_doc_snippets}
  DEPENDS ${PROJECT_SOURCE_DIR}/README.md ${dyntraj_doc_pages}
          ${CMAKE_CURRENT_SOURCE_DIR}/extract_cpp_blocks.py ${CMAKE_CURRENT_SOURCE_DIR}/doc_blocks.py
  COMMENT "Extracting the C++ examples of README.md and docs/*.md" VERBATIM)
add_executable(test_doc_snippets ${dyntraj_doc_snippets})
target_link_libraries(test_doc_snippets PRIVATE dyntraj::dyntraj)
set_target_properties(test_doc_snippets PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME docs_cpp_snippets COMMAND test_doc_snippets)
set_tests_properties(docs_cpp_snippets PROPERTIES LABELS docs TIMEOUT 120)

if(TARGET dyntraj_cli)
  add_test(NAME docs_blocks
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_doc_blocks.py
                   $<TARGET_FILE:dyntraj_cli> ${PROJECT_SOURCE_DIR})
  # Races and sweeps of the documented examples: the Release run only (labelled slow).
  set_tests_properties(docs_blocks PROPERTIES LABELS "docs;slow" TIMEOUT 600)
endif()
