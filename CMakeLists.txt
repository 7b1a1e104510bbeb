# ppc: planar partition postal code maps in PostgreSQL/PostGIS.
#
#   src/core  -> libppc_core.a (C++17, CGAL, no PostgreSQL headers)
#   src/pg    -> ppc.so (plain C glue: fmgr, SPI, SRF, errors) + libppc_core.a
#   test/unit -> ppc_unit_tests (GoogleTest, no database)
#   test/gen  -> ppc_gentown (synthetic cadastral towns)
#
# Options: -DPPC_SANITIZE=ON builds core + unit tests with ASan/UBSan (the
# PostgreSQL module is then not built: a sanitized .so cannot be loaded into
# an unsanitized server).
cmake_minimum_required(VERSION 3.18)
project(ppc VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
# -g doubles CGAL compile time: keep RelWithDebInfo lean.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1")
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g")

option(PPC_SANITIZE "build core and unit tests with AddressSanitizer and UBSan" OFF)
option(PPC_MODULE "build the PostgreSQL module" ON)
option(BUILD_TESTING "build the unit tests (GoogleTest)" ON)

set(PPC_WARNINGS -Wall -Wextra -Werror)

# -DPG_CONFIG=/path/to/pg_config chooses the PostgreSQL (as PGXS's PG_CONFIG).
find_program(PG_CONFIG pg_config PATHS /usr/lib/postgresql/15/bin)
find_library(GMP_LIB gmp REQUIRED)
find_library(MPFR_LIB mpfr REQUIRED)

# ---- the pure core ----
file(GLOB PPC_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/core/*.cpp)
add_library(ppc_core STATIC ${PPC_CORE_SOURCES})
target_include_directories(ppc_core PUBLIC ${CMAKE_SOURCE_DIR}/src/core)
target_compile_options(ppc_core PRIVATE ${PPC_WARNINGS} -fvisibility=hidden -fvisibility-inlines-hidden)
# CGAL reports failed preconditions as exceptions (caught in capi.cpp);
# keep them on: with NDEBUG bad input would corrupt silently.
target_compile_definitions(ppc_core PUBLIC CGAL_HEADER_ONLY=1)
find_package(Threads REQUIRED)
target_link_libraries(ppc_core PUBLIC ${MPFR_LIB} ${GMP_LIB} Threads::Threads)

if(PPC_SANITIZE)
  # vptr: CGAL downcasts DCEL records to their handle classes by design.
  set(PPC_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # GCC 12 reports -Wmaybe-uninitialized false positives inside CGAL's
  # headers once sanitizers change inlining; only this build silences it.
  target_compile_options(ppc_core PUBLIC ${PPC_SAN_FLAGS} -Wno-maybe-uninitialized)
  target_link_options(ppc_core PUBLIC ${PPC_SAN_FLAGS})
  set(PPC_MODULE OFF)
endif()

# ---- unit tests (make test builds them, in build-asan/) ----
if(BUILD_TESTING)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB PPC_UNIT_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/test/unit/*.cpp)
  add_executable(ppc_unit_tests ${PPC_UNIT_SOURCES})
  target_compile_options(ppc_unit_tests PRIVATE ${PPC_WARNINGS})
  target_link_libraries(ppc_unit_tests PRIVATE ppc_core GTest::gtest GTest::gtest_main)
  add_test(NAME unit COMMAND ppc_unit_tests)
endif()

# ---- town generator ----
if(EXISTS ${CMAKE_SOURCE_DIR}/test/gen/gentown.cpp)
  add_executable(ppc_gentown ${CMAKE_SOURCE_DIR}/test/gen/gentown.cpp)
  target_compile_options(ppc_gentown PRIVATE ${PPC_WARNINGS})
endif()

# ---- the PostgreSQL module ----
if(PPC_MODULE)
  if(NOT PG_CONFIG)
    message(FATAL_ERROR "pg_config not found: install postgresql-server-dev-15 (scripts/install-deps.sh)")
  endif()
  execute_process(COMMAND ${PG_CONFIG} --includedir-server OUTPUT_VARIABLE PG_INCLUDE OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${PG_CONFIG} --pkglibdir OUTPUT_VARIABLE PG_PKGLIBDIR OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${PG_CONFIG} --sharedir OUTPUT_VARIABLE PG_SHAREDIR OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${PG_CONFIG} --version OUTPUT_VARIABLE PG_VERSION_STRING OUTPUT_STRIP_TRAILING_WHITESPACE)
  message(STATUS "PostgreSQL: ${PG_VERSION_STRING} (${PG_INCLUDE})")

  file(GLOB PPC_PG_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/pg/*.c)
  add_library(ppc MODULE ${PPC_PG_SOURCES})
  set_target_properties(ppc PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden)
  target_include_directories(ppc SYSTEM PRIVATE ${PG_INCLUDE})
  target_include_directories(ppc PRIVATE ${CMAKE_SOURCE_DIR}/src/core)
  # Only the fmgr symbols and Pg_magic_func are exported: postgis_sfcgal loads
  # CGAL too, and our CGAL instances must not bind to its weak symbols.
  target_compile_definitions(ppc PRIVATE "PGDLLEXPORT=__attribute__((visibility(\"default\")))")
  target_compile_options(ppc PRIVATE -Wall -Wextra -Werror -Wno-unused-parameter -Wno-sign-compare
                                     -Wno-missing-field-initializers -fno-strict-aliasing -fwrapv)
  target_link_libraries(ppc PRIVATE ppc_core stdc++ -Wl,--exclude-libs,ALL)

  # The install script is the concatenation of sql/install/*.sql in name order.
  file(GLOB PPC_SQL_PARTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/sql/install/*.sql)
  list(SORT PPC_SQL_PARTS)
  set(PPC_SQL ${CMAKE_BINARY_DIR}/ppc--${PROJECT_VERSION}.sql)
  string(REPLACE ";" "|" PPC_SQL_PARTS_ARG "${PPC_SQL_PARTS}")
  add_custom_command(
    OUTPUT ${PPC_SQL}
    COMMAND ${CMAKE_COMMAND} -DOUT=${PPC_SQL} "-DPARTS=${PPC_SQL_PARTS_ARG}" -P ${CMAKE_SOURCE_DIR}/sql/concat.cmake
    DEPENDS ${PPC_SQL_PARTS} ${CMAKE_SOURCE_DIR}/sql/concat.cmake
    COMMENT "Generating ppc--${PROJECT_VERSION}.sql" VERBATIM)
  # Update scripts: a written ppc--A--B.sql as it is; for A--B-pre.sql (B
  # this version) ppc--A--B.sql is generated: that prologue, this version's
  # install parts and A--B-post.sql (sql/updates/README.md).
  file(GLOB PPC_SQL_UPDATES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/sql/updates/ppc--*--*.sql)
  file(GLOB PPC_SQL_UPDATE_PRES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/sql/updates/*--${PROJECT_VERSION}-pre.sql)
  foreach(pre IN LISTS PPC_SQL_UPDATE_PRES)
    get_filename_component(step ${pre} NAME)
    string(REGEX REPLACE "--${PROJECT_VERSION}-pre\\.sql$" "" from "${step}")
    set(post ${CMAKE_SOURCE_DIR}/sql/updates/${from}--${PROJECT_VERSION}-post.sql)
    set(out ${CMAKE_BINARY_DIR}/ppc--${from}--${PROJECT_VERSION}.sql)
    add_custom_command(
      OUTPUT ${out}
      COMMAND ${CMAKE_COMMAND} -DOUT=${out} -DFROM=${from} -DTO=${PROJECT_VERSION} -DPRE=${pre} -DPOST=${post}
              "-DPARTS=${PPC_SQL_PARTS_ARG}" -P ${CMAKE_SOURCE_DIR}/sql/updates/generate.cmake
      DEPENDS ${pre} ${post} ${PPC_SQL_PARTS} ${CMAKE_SOURCE_DIR}/sql/updates/generate.cmake
      COMMENT "Generating ppc--${from}--${PROJECT_VERSION}.sql" VERBATIM)
    list(APPEND PPC_SQL_UPDATES ${out})
  endforeach()
  add_custom_target(ppc_sql ALL DEPENDS ${PPC_SQL} ${PPC_SQL_UPDATES})

  install(TARGETS ppc LIBRARY DESTINATION ${PG_PKGLIBDIR})
  install(FILES ${CMAKE_SOURCE_DIR}/ppc.control ${PPC_SQL} ${PPC_SQL_UPDATES}
          DESTINATION ${PG_SHAREDIR}/extension)
endif()
