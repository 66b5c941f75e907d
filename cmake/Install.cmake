# Installs headers, the library and a relocatable CMake package: find_package(dyntraj) gives
# dyntraj::dyntraj with its Eigen and NLopt dependencies.
include(CMakePackageConfigHelpers)
set(DYNTRAJ_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/dyntraj)

install(DIRECTORY include/dyntraj DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/generated/include/dyntraj/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dyntraj)
install(TARGETS dyntraj EXPORT dyntrajTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT dyntrajTargets NAMESPACE dyntraj:: DESTINATION ${DYNTRAJ_CMAKE_DIR})

configure_package_config_file(cmake/dyntrajConfig.cmake.in
  ${PROJECT_BINARY_DIR}/dyntrajConfig.cmake INSTALL_DESTINATION ${DYNTRAJ_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/dyntrajConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/dyntrajConfig.cmake ${PROJECT_BINARY_DIR}/dyntrajConfigVersion.cmake
        DESTINATION ${DYNTRAJ_CMAKE_DIR})
if(TARGET dyntraj_cli)
  install(TARGETS dyntraj_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES ${DYNTRAJ_PLOT_SCRIPT} DESTINATION ${CMAKE_INSTALL_DATADIR}/dyntraj)
endif()
