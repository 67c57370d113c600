# DM2 for LAMMPS: the law of one pair (dm2law), the LAMMPS plugin (dm2plugin.so) and the C++ tests.
#
#   cmake -S . -B build -G Ninja -DLAMMPS_SOURCE_DIR=<lammps tree> [-DLAMMPS_INSTALL_DIR=<prefix>]
#   ninja -C build && ctest --test-dir build
#
# tools/setup does this with the LAMMPS it builds. The plugin is compiled against the headers of
# LAMMPS_SOURCE_DIR/src with the defines LAMMPS itself is compiled with (as in LAMMPS's
# examples/plugins/LAMMPSInterfaceCXX.cmake); it is not linked to liblammps: the symbols come
# from the lmp or the Python module that loads it, which must be that same LAMMPS version.
cmake_minimum_required(VERSION 3.16)
project(dm2 LANGUAGES CXX)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_BINARY_DIR)
  message(FATAL_ERROR "Build out of source: cmake -S . -B build (remove CMakeCache.txt first)")
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

set(DM2_SRC_DIR ${CMAKE_CURRENT_SOURCE_DIR}/lammps-pkg-dm2/src)
# The pure C++ part (no LAMMPS headers): the law of one pair, testable on its own.
set(DM2_LAW_SOURCES ${DM2_SRC_DIR}/dm2_law.cpp)

########################################################################################
# LAMMPS headers and the defines LAMMPS is compiled with

set(LAMMPS_SOURCE_DIR "" CACHE PATH "LAMMPS source tree (holding src/ and cmake/), or its src/")
set(LAMMPS_INSTALL_DIR "" CACHE PATH
  "LAMMPS install prefix (optional: its LAMMPSConfig.cmake gives the integer sizes)")
set(DM2_LAMMPS_VERSION_OVERRIDE "" CACHE STRING
  "Testing only: claim this LAMMPS version (e.g. '1 Jan 2000') instead of version.h's")
option(BUILD_MPI "LAMMPS is built with MPI (else: the MPI STUBS)" ON)
option(BUILD_OMP "LAMMPS is built with OpenMP" ON)
option(DM2_BUILD_TESTS "Build the C++ tests in tests/cpp (needs GTest)" ON)

if(EXISTS "${LAMMPS_SOURCE_DIR}/src/version.h")
  get_filename_component(LAMMPS_HEADER_DIR "${LAMMPS_SOURCE_DIR}/src" ABSOLUTE)
elseif(EXISTS "${LAMMPS_SOURCE_DIR}/version.h")
  get_filename_component(LAMMPS_HEADER_DIR "${LAMMPS_SOURCE_DIR}" ABSOLUTE)
else()
  message(FATAL_ERROR "LAMMPS_SOURCE_DIR='${LAMMPS_SOURCE_DIR}' holds no src/version.h: "
    "pass -DLAMMPS_SOURCE_DIR=<LAMMPS source tree> (tools/setup does)")
endif()

# The version the plugin is built for: LAMMPS_VERSION of the headers used.
file(STRINGS "${LAMMPS_HEADER_DIR}/version.h" _dm2_version_line
  REGEX "^#define LAMMPS_VERSION \"[^\"]+\"")
if(NOT _dm2_version_line MATCHES "\"([^\"]+)\"")
  message(FATAL_ERROR "No LAMMPS_VERSION in ${LAMMPS_HEADER_DIR}/version.h")
endif()
set(DM2_LAMMPS_VERSION "${CMAKE_MATCH_1}")
if(DM2_LAMMPS_VERSION_OVERRIDE)
  message(WARNING "DM2_LAMMPS_VERSION_OVERRIDE: the plugin claims LAMMPS "
    "'${DM2_LAMMPS_VERSION_OVERRIDE}' instead of '${DM2_LAMMPS_VERSION}' (testing only)")
  set(DM2_LAMMPS_VERSION "${DM2_LAMMPS_VERSION_OVERRIDE}")
endif()
message(STATUS "DM2: LAMMPS headers ${LAMMPS_HEADER_DIR}, version '${DM2_LAMMPS_VERSION}'")

# Integer sizes: from the installed LAMMPS if given, else LAMMPS's default (smallbig).
set(_dm2_sizes_default smallbig)
if(LAMMPS_INSTALL_DIR)
  find_package(LAMMPS CONFIG QUIET PATHS "${LAMMPS_INSTALL_DIR}" NO_DEFAULT_PATH)
  if(TARGET LAMMPS::lammps)
    get_target_property(_dm2_lmp_defs LAMMPS::lammps INTERFACE_COMPILE_DEFINITIONS)
    foreach(_s smallsmall smallbig bigbig)
      string(TOUPPER ${_s} _S)
      if("LAMMPS_${_S}" IN_LIST _dm2_lmp_defs OR "-DLAMMPS_${_S}" IN_LIST _dm2_lmp_defs)
        set(_dm2_sizes_default ${_s})
      endif()
    endforeach()
    message(STATUS "DM2: LAMMPS ${LAMMPS_VERSION} installed in ${LAMMPS_INSTALL_DIR}, "
      "integer sizes ${_dm2_sizes_default}")
  else()
    message(WARNING "No LAMMPSConfig.cmake under LAMMPS_INSTALL_DIR=${LAMMPS_INSTALL_DIR}")
  endif()
endif()
set(LAMMPS_SIZES ${_dm2_sizes_default} CACHE STRING
  "LAMMPS integer sizes (smallbig, bigbig, smallsmall): must match the LAMMPS build")
set_property(CACHE LAMMPS_SIZES PROPERTY STRINGS smallbig bigbig smallsmall)
string(TOUPPER "${LAMMPS_SIZES}" _dm2_sizes)
if(NOT _dm2_sizes MATCHES "^(SMALLBIG|BIGBIG|SMALLSMALL)$")
  message(FATAL_ERROR "LAMMPS_SIZES must be smallbig, bigbig or smallsmall, not ${LAMMPS_SIZES}")
endif()

# lammps_headers: what a translation unit needs to include LAMMPS's class headers.
# Package folders are on the include path as in a LAMMPS build (used only if they exist).
add_library(lammps_headers INTERFACE)
target_include_directories(lammps_headers SYSTEM INTERFACE ${LAMMPS_HEADER_DIR})
foreach(_pkg GRANULAR BPM MOLECULE EXTRA-PAIR EXTRA-FIX EXTRA-COMPUTE OPENMP)
  if(IS_DIRECTORY ${LAMMPS_HEADER_DIR}/${_pkg})
    target_include_directories(lammps_headers SYSTEM INTERFACE ${LAMMPS_HEADER_DIR}/${_pkg})
  endif()
endforeach()
target_compile_definitions(lammps_headers INTERFACE LAMMPS_${_dm2_sizes})
if(BUILD_MPI)
  # No MPI C++ bindings: with them the plugin needs libmpi_cxx and fails to load
  # (undefined MPI::Datatype) in an lmp that does not link it.
  set(MPI_CXX_SKIP_MPICXX TRUE)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_link_libraries(lammps_headers INTERFACE MPI::MPI_CXX)
  target_compile_definitions(lammps_headers INTERFACE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
else()
  target_include_directories(lammps_headers SYSTEM INTERFACE ${LAMMPS_HEADER_DIR}/STUBS)
endif()
if(BUILD_OMP)
  find_package(OpenMP REQUIRED COMPONENTS CXX)
  target_link_libraries(lammps_headers INTERFACE OpenMP::OpenMP_CXX)
  target_compile_definitions(lammps_headers INTERFACE LAMMPS_OMP_COMPAT=4)
endif()

set(DM2_WARNINGS -Wall -Wextra)
# The pair loop takes square roots of positive numbers only: no errno bookkeeping around each
# (GCC and Clang otherwise branch to libm's sqrt to set errno for a negative argument)
# -fno-semantic-interposition: calls between the plugin's own functions go direct (not through
# the PLT) and may be inlined.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(DM2_OPT_FLAGS -fno-math-errno -fno-semantic-interposition)
endif()

########################################################################################
# dm2law: the law of one pair, pure C++

add_library(dm2law STATIC ${DM2_LAW_SOURCES})
target_include_directories(dm2law PUBLIC ${DM2_SRC_DIR})
target_compile_options(dm2law PRIVATE ${DM2_WARNINGS} ${DM2_OPT_FLAGS})
set_target_properties(dm2law PROPERTIES POSITION_INDEPENDENT_CODE ON)

########################################################################################
# dm2plugin.so: every other source of the package (LAMMPS auto-loads files named *plugin.so)

file(GLOB DM2_PLUGIN_SOURCES CONFIGURE_DEPENDS ${DM2_SRC_DIR}/*.cpp)
list(REMOVE_ITEM DM2_PLUGIN_SOURCES ${DM2_LAW_SOURCES})
add_library(dm2plugin MODULE ${DM2_PLUGIN_SOURCES})
target_link_libraries(dm2plugin PRIVATE dm2law lammps_headers)
target_compile_definitions(dm2plugin PRIVATE "DM2_LAMMPS_VERSION=\"${DM2_LAMMPS_VERSION}\"")
target_compile_options(dm2plugin PRIVATE ${DM2_WARNINGS} ${DM2_OPT_FLAGS})
set_target_properties(dm2plugin PROPERTIES PREFIX "" SUFFIX ".so")
if(CMAKE_SYSTEM_NAME STREQUAL Darwin)
  set_target_properties(dm2plugin PROPERTIES LINK_FLAGS "-Wl,-undefined,dynamic_lookup")
else()
  set_target_properties(dm2plugin PROPERTIES LINK_FLAGS "-rdynamic")
endif()

########################################################################################
# C++ tests: each tests/cpp/*.cpp is one GoogleTest executable linked to dm2law

file(GLOB DM2_CPP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/cpp/*.cpp)
if(DM2_BUILD_TESTS AND DM2_CPP_TESTS)
  find_package(GTest)
  if(NOT GTest_FOUND)
    message(FATAL_ERROR "tests/cpp has tests but GTest was not found (Debian: googletest "
      "libgtest-dev, which tools/setup installs); or configure with -DDM2_BUILD_TESTS=OFF")
  endif()
  enable_testing()
  include(GoogleTest)
  foreach(_test_src ${DM2_CPP_TESTS})
    get_filename_component(_test ${_test_src} NAME_WE)
    add_executable(${_test} ${_test_src})
    target_link_libraries(${_test} PRIVATE dm2law GTest::gtest_main)
    target_compile_options(${_test} PRIVATE ${DM2_WARNINGS})
    gtest_discover_tests(${_test} DISCOVERY_TIMEOUT 60)
  endforeach()
endif()
