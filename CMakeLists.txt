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

option(QUADLAB_UNITY "Unity build: 8 sources per translation unit (a clean build in about half the time; off for quick edits of one file)" ON)
if(QUADLAB_UNITY)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()

add_compile_options(-Wall -Wextra)
# AddressSanitizer + UndefinedBehaviorSanitizer instrument the code under test: quadlab_core,
# quadlab_server, the quadlab binary and the C baseline (quadlab_sanitize below). The test code
# links the runtime but is not instrumented: GCC 12 spent 100 s on one server test file with
# both sanitizers at -O1 (23 s without; 2 cores, measured), and the checks belong on the code
# the tests drive. UBSan's null, alignment and vptr checks are off: they doubled the compile
# time of the library sources (server/wire/codec.cpp 95 s -> 59 s, before its split), a null dereference is still
# reported by ASan as a SEGV with its stack, x86-64 has no alignment traps, and nothing here
# relies on dynamic_cast across hierarchies. The checks that matter for a simulator stay:
# signed overflow, shifts, bounds, division by zero, bool/enum loads, unreachable, return.
set(QUADLAB_SANITIZE_FLAGS "")
if(QUADLAB_SANITIZE)
  set(QUADLAB_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize=null,alignment,vptr
                             -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # GCC 12's -Wmaybe-uninitialized fires inside libstdc++'s <regex> (std::function in
  # _NFA::_M_insert_repeat) once ASan instruments it: a known false positive of the sanitizer
  # build only. The Release build keeps the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  add_link_options(-fsanitize=address,undefined)
  # Eigen decides how it allocates from __SANITIZE_ADDRESS__ (Memory.h: glibc's aligned malloc
  # unless ASan, else its own aligned_malloc with the original pointer stored in front). With
  # instrumented and uninstrumented objects in one binary the two meet: an Eigen vector made by
  # an inline function of a test was freed by src/analysis.cpp's handmade_aligned_free (ASan:
  # heap-buffer-overflow 8 bytes before the block, 12 AnalysisTest cases). One choice for all.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=0)
  # For the tests' own scaling (tests/server/net_support.hpp: kSanitized), which cannot see
  # __SANITIZE_ADDRESS__ in their uninstrumented code.
  add_compile_definitions(QUADLAB_SANITIZED=1)
endif()
function(quadlab_sanitize target)
  target_compile_options(${target} PRIVATE ${QUADLAB_SANITIZE_FLAGS})
endfunction()
# ThreadSanitizer instruments everything, the tests included: a race is between two accesses,
# and an uninstrumented one (a test's atomic flag) would hide the synchronisation it carries.
if(QUADLAB_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
# server/wire/openapi*.cpp (openapi.cpp and its schemas, openapi_schemas*.cpp by topic) are one
# large nlohmann::json literal and no logic, built when the document is asked for: GCC 12 spent
# 94 s on it at -O3, over 15 min instrumented at -O2 and 70 s instrumented at -O0 (2 cores,
# measured, when it was one file). -O0 and no sanitizer keep them seconds. They are a target of
# their own (quadlab_openapi, below), one translation unit in a unity build: as six they cost
# 13-21 s each, mostly the same headers parsed again. A new file of the document must match the
# glob (and so stays out of the fuzzer too, tests/CMakeLists.txt).
file(GLOB QUADLAB_OPENAPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/server/wire/openapi*.cpp)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(SQLite3 REQUIRED)  # Debian libsqlite3-dev: the gain-set store (server/store/)
find_package(CLI11 CONFIG REQUIRED)  # Debian libcli11-dev: the flags of `quadlab run`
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
quadlab_sanitize(quadlab_core)

# The hand-written C baseline of the PID/ADRC step (issue 6): plain C, -O2, no quadlab code.
# Used by the benchmarks and by the baseline-equivalence tests in core_tests, which must run
# with or without Google Benchmark (QUADLAB_BENCH=OFF in the sanitizer builds).
add_library(quadlab_baseline_c STATIC ${CMAKE_SOURCE_DIR}/bench/baseline_c.c)
target_include_directories(quadlab_baseline_c PUBLIC ${CMAKE_SOURCE_DIR}/bench)
target_compile_options(quadlab_baseline_c PRIVATE -O2)
set_target_properties(quadlab_baseline_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_link_libraries(quadlab_baseline_c PUBLIC m)
quadlab_sanitize(quadlab_baseline_c)

# --- server, JSON codec, CLI -------------------------------------------------
# server/ in folders (docs/architecture.md): wire/ the messages (decode, encode, OpenAPI), http/
# the httplib adapter and guards, live/ the sessions, api/ the route table and its handlers,
# batch/ simulate and sweeps, cli/ the commands, store/ SQLite; main.cpp is the binary.
set(QUADLAB_SERVER_DIRS wire http live api batch cli store)
set(QUADLAB_SERVER_SOURCES)
set(QUADLAB_SERVER_INCLUDES ${CMAKE_SOURCE_DIR}/server)
foreach(dir ${QUADLAB_SERVER_DIRS})
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/server/${dir}/*.cpp)
  list(APPEND QUADLAB_SERVER_SOURCES ${_sources})
  list(APPEND QUADLAB_SERVER_INCLUDES ${CMAKE_SOURCE_DIR}/server/${dir})
endforeach()
list(REMOVE_ITEM QUADLAB_SERVER_SOURCES ${QUADLAB_OPENAPI_SOURCES})
add_library(quadlab_openapi OBJECT ${QUADLAB_OPENAPI_SOURCES})
set_target_properties(quadlab_openapi PROPERTIES UNITY_BUILD_BATCH_SIZE 0)  # all in one
target_compile_options(quadlab_openapi PRIVATE -O0 -fno-sanitize=all)
target_include_directories(quadlab_openapi PRIVATE ${QUADLAB_SERVER_INCLUDES})
target_compile_definitions(quadlab_openapi PRIVATE QUADLAB_VERSION="${PROJECT_VERSION}"
                                                   QUADLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(quadlab_openapi PRIVATE quadlab_core nlohmann_json::nlohmann_json
                                              httplib::httplib SQLite::SQLite3)
add_library(quadlab_server STATIC ${QUADLAB_SERVER_SOURCES} $<TARGET_OBJECTS:quadlab_openapi>)
target_include_directories(quadlab_server PUBLIC ${QUADLAB_SERVER_INCLUDES})
target_compile_definitions(quadlab_server PUBLIC QUADLAB_VERSION="${PROJECT_VERSION}"
                                                 QUADLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(quadlab_server PUBLIC quadlab_core nlohmann_json::nlohmann_json
                                            httplib::httplib Threads::Threads SQLite::SQLite3)
# CLI11 (Debian's libcli11-dev, header-only): the flags of `quadlab run` and `quadlab serve`
# (server/cli/).
target_link_libraries(quadlab_server PRIVATE CLI11::CLI11)
quadlab_sanitize(quadlab_server)

add_executable(quadlab server/main.cpp)
target_link_libraries(quadlab PRIVATE quadlab_server)
quadlab_sanitize(quadlab)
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
