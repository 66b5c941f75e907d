# Dependencies of the core library: Eigen 3.4 and NLopt, both from Debian packages
# (libeigen3-dev, libnlopt-cxx-dev). Shared by the build and by dyntrajConfig.cmake.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Debian ships two NLopt package configs (nlopt and nlopt_cxx) under the same package name; either
# library carries the C API that src/ uses, so take whichever target was found.
find_package(NLopt CONFIG REQUIRED)
get_filename_component(NLopt_DIR "${NLopt_DIR}" ABSOLUTE)
if(TARGET NLopt::nlopt)
  set(DYNTRAJ_NLOPT_TARGET NLopt::nlopt)
elseif(TARGET NLopt::nlopt_cxx)
  set(DYNTRAJ_NLOPT_TARGET NLopt::nlopt_cxx)
else()
  message(FATAL_ERROR "NLopt was found but provides neither NLopt::nlopt nor NLopt::nlopt_cxx")
endif()
