# Ipopt and the package's own KKT solver (docs/kkt_solver.md).
#
# Defines the interface target auv_docking_ipopt (Ipopt's headers, flags and libraries) and
# AUV_DOCKING_HAVE_HSL_LOADER (ON/OFF). SparseLdl is installed into Ipopt as its MA27 through
# Ipopt's HSL loader (HSLLoader.h, LSL_setMA27), which Ipopt 3.11 and 3.12 have and Ipopt 3.14
# dropped. Without that API the package builds without the custom solver
# (src/kkt/ipopt_ldl.cpp compiles to "not available"), solver.linear_solver `auto` resolves to
# mumps, and `ldl` is a configuration error.
#
# Cache variable: IPOPT_INCLUDE_DIR, the folder holding Ipopt's headers (default: pkg-config's).
# Needs pkg_check_modules(IPOPT ... ipopt) to have run.

set(IPOPT_INCLUDE_DIR "${IPOPT_INCLUDE_DIRS}" CACHE PATH
  "Folder with Ipopt's headers (IpTNLP.hpp; HSLLoader.h where Ipopt has the HSL loader)")

# The checks' results are cached: run them again when the folder changes.
if(NOT "${IPOPT_INCLUDE_DIR}" STREQUAL "${_AUV_DOCKING_HSL_CHECKED_DIR}")
  unset(AUV_DOCKING_HAVE_HSLLOADER_H CACHE)
  unset(AUV_DOCKING_HAVE_LSL_SETMA27 CACHE)
endif()
set(_AUV_DOCKING_HSL_CHECKED_DIR "${IPOPT_INCLUDE_DIR}" CACHE INTERNAL "")

include(CheckIncludeFileCXX)
include(CheckCXXSourceCompiles)
set(_saved_required_includes "${CMAKE_REQUIRED_INCLUDES}")
set(_saved_required_definitions "${CMAKE_REQUIRED_DEFINITIONS}")
set(_saved_required_libraries "${CMAKE_REQUIRED_LIBRARIES}")
set(_saved_required_quiet "${CMAKE_REQUIRED_QUIET}")
set(CMAKE_REQUIRED_INCLUDES ${IPOPT_INCLUDE_DIR})
set(CMAKE_REQUIRED_DEFINITIONS ${IPOPT_CFLAGS_OTHER})
set(CMAKE_REQUIRED_LIBRARIES ${IPOPT_LINK_LIBRARIES})
set(CMAKE_REQUIRED_QUIET ON)
check_include_file_cxx(HSLLoader.h AUV_DOCKING_HAVE_HSLLOADER_H)
if(AUV_DOCKING_HAVE_HSLLOADER_H)
  # Compiled and linked: the header declares the MA27 hook and libipopt defines it.
  check_cxx_source_compiles("
#include <HSLLoader.h>
int main() {
  LSL_setMA27(nullptr, nullptr, nullptr, nullptr);
  return LSL_isMA27available();
}" AUV_DOCKING_HAVE_LSL_SETMA27)
endif()
set(CMAKE_REQUIRED_INCLUDES "${_saved_required_includes}")
set(CMAKE_REQUIRED_DEFINITIONS "${_saved_required_definitions}")
set(CMAKE_REQUIRED_LIBRARIES "${_saved_required_libraries}")
set(CMAKE_REQUIRED_QUIET "${_saved_required_quiet}")

if(AUV_DOCKING_HAVE_HSLLOADER_H AND AUV_DOCKING_HAVE_LSL_SETMA27)
  set(AUV_DOCKING_HAVE_HSL_LOADER ON)
else()
  set(AUV_DOCKING_HAVE_HSL_LOADER OFF)
endif()
# Said once per build folder (and again when the answer changes).
if(NOT "${AUV_DOCKING_HAVE_HSL_LOADER}" STREQUAL "${_AUV_DOCKING_HSL_REPORTED}")
  if(AUV_DOCKING_HAVE_HSL_LOADER)
    message(STATUS "auv_docking: Ipopt's HSL loader found in ${IPOPT_INCLUDE_DIR}: the ldl KKT "
                   "solver (SparseLdl as Ipopt's MA27) is built in")
  elseif(NOT AUV_DOCKING_HAVE_HSLLOADER_H)
    message(WARNING "auv_docking: ${IPOPT_INCLUDE_DIR} has no HSLLoader.h (Ipopt >= 3.13 dropped "
                    "it): the ldl KKT solver is left out, solver.linear_solver auto means mumps "
                    "and ldl is a configuration error (docs/kkt_solver.md)")
  else()
    message(WARNING "auv_docking: HSLLoader.h in ${IPOPT_INCLUDE_DIR} has no usable LSL_setMA27 "
                    "(see CMakeFiles/CMakeError.log): the ldl KKT solver is left out, "
                    "solver.linear_solver auto means mumps and ldl is a configuration error "
                    "(docs/kkt_solver.md)")
  endif()
  set(_AUV_DOCKING_HSL_REPORTED "${AUV_DOCKING_HAVE_HSL_LOADER}" CACHE INTERNAL "")
endif()

if(NOT TARGET auv_docking_ipopt)
  add_library(auv_docking_ipopt INTERFACE)
  target_include_directories(auv_docking_ipopt INTERFACE ${IPOPT_INCLUDE_DIR})
  target_compile_options(auv_docking_ipopt INTERFACE ${IPOPT_CFLAGS_OTHER})
  target_link_libraries(auv_docking_ipopt INTERFACE ${IPOPT_LINK_LIBRARIES})
endif()
