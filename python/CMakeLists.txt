# The Python package `dyntraj` (docs/python.md): the compiled module _dyntraj (pybind11, linked
# statically to the library and the race simulator) beside the pure-Python files, laid out in
# <build>/python/dyntraj so PYTHONPATH=<build>/python imports it from the build tree.
file(GLOB DYNTRAJ_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# No link-time optimisation (pybind11 adds it in Release): the hot loops are inline headers compiled
# into the module anyway, and the serial LTO link cost minutes on 2 cores.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(_dyntraj MODULE ${DYNTRAJ_PYTHON_SOURCES})
target_link_libraries(_dyntraj PRIVATE dyntraj::dyntraj dyntraj_sim)
# Scenario files are parsed by the program's input library (tools/dyntraj), when it is built.
if(TARGET dyntraj_cli_input)
  target_link_libraries(_dyntraj PRIVATE dyntraj_cli_input)
  target_compile_definitions(_dyntraj PRIVATE DYNTRAJ_PYTHON_SCENARIOS=1)
endif()
set(DYNTRAJ_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/dyntraj)
set_target_properties(_dyntraj PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${DYNTRAJ_PYTHON_PACKAGE_DIR})
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(_dyntraj PRIVATE -Wall -Wextra -Wpedantic)
endif()

# The pure-Python part, copied next to the module whenever it changes.
file(GLOB DYNTRAJ_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dyntraj/*)
set(copied)
foreach(file ${DYNTRAJ_PYTHON_FILES})
  get_filename_component(name ${file} NAME)
  if(name STREQUAL "__pycache__")
    continue()
  endif()
  add_custom_command(OUTPUT ${DYNTRAJ_PYTHON_PACKAGE_DIR}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${file} ${DYNTRAJ_PYTHON_PACKAGE_DIR}/${name}
                     DEPENDS ${file} VERBATIM)
  list(APPEND copied ${DYNTRAJ_PYTHON_PACKAGE_DIR}/${name})
endforeach()
# `dyntraj_python` builds the whole package: the module and its Python files.
add_custom_target(dyntraj_python ALL DEPENDS _dyntraj ${copied})

# cmake --install: where that Python looks under the prefix. Debian: /usr/local/lib/python3.X/
# dist-packages (the default prefix) or /usr/lib/python3/dist-packages; elsewhere
# lib/python3.X/site-packages. Any other prefix needs PYTHONPATH (docs/python.md).
set(dyntraj_python_version python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR})
if(NOT Python3_SITEARCH MATCHES "dist-packages")
  set(dyntraj_site lib/${dyntraj_python_version}/site-packages)
elseif(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(dyntraj_site lib/python3/dist-packages)
else()
  set(dyntraj_site lib/${dyntraj_python_version}/dist-packages)
endif()
set(DYNTRAJ_PYTHON_INSTALL_DIR ${dyntraj_site}
    CACHE STRING "Where `cmake --install` puts the dyntraj Python package (relative to the prefix)")
if(DYNTRAJ_INSTALL)
  install(TARGETS _dyntraj LIBRARY DESTINATION ${DYNTRAJ_PYTHON_INSTALL_DIR}/dyntraj
          COMPONENT python)
  install(FILES ${copied} DESTINATION ${DYNTRAJ_PYTHON_INSTALL_DIR}/dyntraj COMPONENT python)
endif()

# The pytest suite (python/tests) and the examples (examples/python), run with the interpreter the
# module was built for, on the package in the build tree.
if(DYNTRAJ_BUILD_TESTS)
  set(dyntraj_python_env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "PYTHONDONTWRITEBYTECODE=1"
                         "MPLBACKEND=Agg")
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests
                   --dyntraj-cli=$<$<TARGET_EXISTS:dyntraj_cli>:$<TARGET_FILE:dyntraj_cli>>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python_tests PROPERTIES LABELS python TIMEOUT 300
                                               ENVIRONMENT "${dyntraj_python_env}")
  file(GLOB DYNTRAJ_PYTHON_EXAMPLES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/python/*.py)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/example_output)
  foreach(example ${DYNTRAJ_PYTHON_EXAMPLES})
    get_filename_component(name ${example} NAME_WE)
    add_test(NAME python_example_${name}
             COMMAND ${Python3_EXECUTABLE} ${example}
                     ${CMAKE_CURRENT_BINARY_DIR}/example_output/${name}.png
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(python_example_${name} PROPERTIES LABELS python TIMEOUT 120
                                                            ENVIRONMENT "${dyntraj_python_env}")
  endforeach()
  if(DYNTRAJ_INSTALL)
    add_test(NAME python_install
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_install.py
                     ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                     ${CMAKE_CURRENT_BINARY_DIR}/install_check ${PROJECT_VERSION})
    set_tests_properties(python_install PROPERTIES LABELS install TIMEOUT 600)
  endif()
endif()
