cmake_minimum_required(VERSION 3.20)
project(quadlab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(QUADLAB_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(QUADLAB_TSAN "Build with ThreadSanitizer" OFF)
option(QUADLAB_BENCH "Build the Google Benchmark benchmarks" ON)
option(QUADLAB_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

add_compile_options(-Wall -Wextra)
if(QUADLAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # GCC 12's -Wmaybe-uninitialized fires inside libstdc++'s <regex> (std::function in
  # _NFA::_M_insert_repeat) once ASan instruments it: a known false positive of the sanitizer
  # build only. The Release build keeps the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  add_link_options(-fsanitize=address,undefined)
endif()
if(QUADLAB_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(QUADLAB_SANITIZE OR QUADLAB_TSAN)
  # server/openapi.cpp is one large nlohmann::json literal and no logic: instrumented at -O2,
  # GCC 12 spent over 15 min on it alone (2026-12-20, 2 cores). -O0 keeps it seconds.
  set_source_files_properties(server/openapi.cpp PROPERTIES COMPILE_OPTIONS "-O0")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(SQLite3 REQUIRED)  # Debian libsqlite3-dev: the gain-set store (server/store/)
find_package(httplib CONFIG QUIET)
if(NOT TARGET httplib::httplib)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  add_library(httplib::httplib ALIAS PkgConfig::HTTPLIB)
endif()

# --- simulation core: no I/O, no threads, no clocks -------------------------
file(GLOB QUADLAB_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
add_library(quadlab_core STATIC ${QUADLAB_CORE_SOURCES})
target_include_directories(quadlab_core PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(quadlab_core PUBLIC Eigen3::Eigen)

# The hand-written C baseline of the PID/ADRC step (issue 6): plain C, -O2, no quadlab code.
# Used by the benchmarks and by the baseline-equivalence tests in core_tests, which must run
# with or without Google Benchmark (QUADLAB_BENCH=OFF in the sanitizer builds).
add_library(quadlab_baseline_c STATIC ${CMAKE_SOURCE_DIR}/bench/baseline_c.c)
target_include_directories(quadlab_baseline_c PUBLIC ${CMAKE_SOURCE_DIR}/bench)
target_compile_options(quadlab_baseline_c PRIVATE -O2)
set_target_properties(quadlab_baseline_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_link_libraries(quadlab_baseline_c PUBLIC m)

# --- server, JSON codec, CLI -------------------------------------------------
file(GLOB QUADLAB_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/server/*.cpp
     ${CMAKE_SOURCE_DIR}/server/store/*.cpp)
list(REMOVE_ITEM QUADLAB_SERVER_SOURCES ${CMAKE_SOURCE_DIR}/server/main.cpp)
add_library(quadlab_server STATIC ${QUADLAB_SERVER_SOURCES})
target_include_directories(quadlab_server PUBLIC ${CMAKE_SOURCE_DIR}/server
                                                  ${CMAKE_SOURCE_DIR}/server/store)
target_compile_definitions(quadlab_server PUBLIC QUADLAB_VERSION="${PROJECT_VERSION}"
                                                 QUADLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(quadlab_server PUBLIC quadlab_core nlohmann_json::nlohmann_json
                                            httplib::httplib Threads::Threads SQLite::SQLite3)

add_executable(quadlab server/main.cpp)
target_link_libraries(quadlab PRIVATE quadlab_server)
set_target_properties(quadlab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# --- tests -------------------------------------------------------------------
enable_testing()
add_subdirectory(tests)

if(QUADLAB_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: benchmarks skipped")
  endif()
endif()
