# ppc fuzz targets (libFuzzer): a standalone CMake project, separate from the
# top-level build so that its clang + sanitizer flags never reach ppc.so.
#
#   cmake -S test/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++
#   cmake --build build-fuzz -j2
#
# or simply scripts/fuzz.sh (see test/fuzz/README.md).
#
# The core (src/core/*.cpp) is compiled with -fsanitize=fuzzer-no-link (edge
# coverage for libFuzzer) plus ASan and UBSan; each target links it with
# -fsanitize=fuzzer (libFuzzer's main). CGAL's assertions stay on, as in the
# main build: a failed CGAL precondition becomes an exception that capi.cpp
# turns into PPC_EINTERNAL, which the targets treat as a bug.
cmake_minimum_required(VERSION 3.18)
if(NOT CMAKE_CXX_COMPILER)
  set(CMAKE_CXX_COMPILER clang++)
endif()
project(ppc_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Fuzz)
endif()
# Optimised (executions per second matter) with line tables for the reports.
set(CMAKE_CXX_FLAGS_FUZZ "-O2 -gline-tables-only")

get_filename_component(PPC_TOP ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

# CGAL 5.5 is header-only. As in the main build, the core uses CGAL's headers
# with GMP and MPFR directly (not the CGAL::CGAL target, which would add
# CGAL_USE_GMPXX and change Epeck's exact number type): the fuzzed code is
# the code ppc.so runs. find_package only checks that CGAL is there.
find_package(CGAL REQUIRED)
find_library(GMP_LIB gmp REQUIRED)
find_library(MPFR_LIB mpfr REQUIRED)

set(PPC_FUZZ_WARNINGS -Wall -Wextra -Werror)
# vptr: CGAL downcasts DCEL records to their handle classes by design (as in
# the main build's PPC_SANITIZE). Every UBSan finding aborts.
set(PPC_FUZZ_SAN address,undefined)
set(PPC_FUZZ_SAN_FLAGS -fsanitize=${PPC_FUZZ_SAN} -fno-sanitize=vptr -fno-sanitize-recover=all -fno-omit-frame-pointer)

file(GLOB PPC_CORE_SOURCES CONFIGURE_DEPENDS ${PPC_TOP}/src/core/*.cpp)
add_library(ppc_core_fuzz STATIC ${PPC_CORE_SOURCES})
target_include_directories(ppc_core_fuzz PUBLIC ${PPC_TOP}/src/core)
target_compile_definitions(ppc_core_fuzz PUBLIC CGAL_HEADER_ONLY=1)
target_compile_options(ppc_core_fuzz PRIVATE ${PPC_FUZZ_WARNINGS} -fsanitize=fuzzer-no-link ${PPC_FUZZ_SAN_FLAGS})
target_link_libraries(ppc_core_fuzz PUBLIC ${MPFR_LIB} ${GMP_LIB})

foreach(target fuzz_wkb fuzz_pipeline fuzz_locator)
  add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target}.cpp)
  target_compile_options(${target} PRIVATE ${PPC_FUZZ_WARNINGS} -fsanitize=fuzzer ${PPC_FUZZ_SAN_FLAGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer ${PPC_FUZZ_SAN_FLAGS})
  target_link_libraries(${target} PRIVATE ppc_core_fuzz)
endforeach()
