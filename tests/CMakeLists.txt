find_package(GTest REQUIRED)
include(GoogleTest)

# The unit and integration tests (core_tests, server_tests). scripts/test.sh turns them off in
# the Release build of a full run, which builds them under the sanitizers instead and runs only
# the browser tests against the Release binary (docs/testing.md, "What runs").
option(QUADLAB_UNIT_TESTS "Build core_tests and server_tests" ON)
if(QUADLAB_UNIT_TESTS)
# Core tests: tests/core/*.cpp, no server, no sockets (with the C baseline of bench/baseline_c.c
# for the baseline-equivalence tests).
file(GLOB CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_executable(core_tests ${CORE_TEST_SOURCES})
target_link_libraries(core_tests PRIVATE quadlab_core quadlab_baseline_c GTest::gtest_main)
# Test code compiles at -O1: the code under test keeps the build's optimisation, and the test
# bodies (large functions of gtest and nlohmann::json templates) built at -O3 cost twice as
# much compile time for no gain (tests/server/bad_input_test.cpp: 45 s at -O3, 23 s at -O1).
set(QUADLAB_TEST_OPT -O1)
target_compile_options(core_tests PRIVATE ${QUADLAB_TEST_OPT})
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)

# Server tests: tests/server/*.cpp, in-process server on a free port.
file(GLOB SERVER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/server/*.cpp)
if(SERVER_TEST_SOURCES)
  add_executable(server_tests ${SERVER_TEST_SOURCES})
  target_link_libraries(server_tests PRIVATE quadlab_server GTest::gtest_main)
  target_compile_options(server_tests PRIVATE ${QUADLAB_TEST_OPT})
  # The slow-client test runs the real binary (SIGTERM through ServeMain).
  target_compile_definitions(server_tests PRIVATE QUADLAB_BINARY="$<TARGET_FILE:quadlab>")
  # The binary, for the tests that start `quadlab serve` as a process (exit codes, kill -9).
  target_compile_definitions(server_tests PRIVATE QUADLAB_BIN="$<TARGET_FILE:quadlab>")
  # The recorded outputs and answers of the golden tests (tests/server/golden_test.cpp).
  target_compile_definitions(server_tests PRIVATE QUADLAB_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
  add_dependencies(server_tests quadlab)
  gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server)
endif()

endif()

# Browser tests: playwright-core + Debian's chromium, run only when both are installed.
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/browser/run.mjs)
  add_test(NAME browser
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/run.mjs
                   --quadlab $<TARGET_FILE:quadlab> --web-root ${CMAKE_SOURCE_DIR}/web
                   --artifacts ${CMAKE_BINARY_DIR}/artifacts)
  set_tests_properties(browser PROPERTIES LABELS browser TIMEOUT 300)
  # What got in a new user's way (issue 14): typed values, vehicles, layout, autoscale, offline.
  add_test(NAME browser_ux
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/ux.mjs
                   --quadlab $<TARGET_FILE:quadlab> --web-root ${CMAKE_SOURCE_DIR}/web
                   --artifacts ${CMAKE_BINARY_DIR}/artifacts)
  set_tests_properties(browser_ux PROPERTIES LABELS browser TIMEOUT 660)
  # Access control (issue 20): token prompt, cookie flow, viewer page.
  add_test(NAME browser_access
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/access.mjs
                   --quadlab $<TARGET_FILE:quadlab> --web-root ${CMAKE_SOURCE_DIR}/web
                   --artifacts ${CMAKE_BINARY_DIR}/artifacts)
  set_tests_properties(browser_access PROPERTIES LABELS browser TIMEOUT 300)
  # Linear analysis on the page and tuning by bandwidth (issue 16).
  add_test(NAME browser_analysis
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/analysis.mjs
                   --quadlab $<TARGET_FILE:quadlab> --web-root ${CMAKE_SOURCE_DIR}/web
                   --artifacts ${CMAKE_BINARY_DIR}/artifacts)
  set_tests_properties(browser_analysis PROPERTIES LABELS browser TIMEOUT 480)
  # The served OpenAPI document through a real validator (@apidevtools/swagger-parser 12.x);
  # no browser, but the same npm folder and the same Release binary.
  add_test(NAME openapi_validate
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/openapi_validate.mjs
                   --quadlab $<TARGET_FILE:quadlab>)
  set_tests_properties(openapi_validate PROPERTIES LABELS browser TIMEOUT 120)
endif()

# libFuzzer target over the request decoders (clang only): configure a separate build with
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DQUADLAB_FUZZ=ON
# and run `build-fuzz/tests/decode_fuzz build-fuzz/corpus tests/fuzz/corpus` (docs/security.md).
# ctest runs it for a bounded 30 s (new inputs go to the build tree, not the source tree).
if(QUADLAB_FUZZ)
  # The decoders and the core they validate against; not src/analysis.cpp (Eigen, no decoder
  # uses it), which alone took clang minutes with the fuzzer's instrumentation.
  set(FUZZ_CORE_SOURCES ${QUADLAB_CORE_SOURCES})
  list(REMOVE_ITEM FUZZ_CORE_SOURCES ${CMAKE_SOURCE_DIR}/src/analysis.cpp)
  file(GLOB FUZZ_WIRE_SOURCES ${CMAKE_SOURCE_DIR}/server/wire/*.cpp)  # the whole wire layer
  list(REMOVE_ITEM FUZZ_WIRE_SOURCES ${QUADLAB_OPENAPI_SOURCES})  # openapi*.cpp: needs api.hpp
  # Encoders of live/'s structs (and of IsoTime, store/): no decoder, other include folders.
  list(REMOVE_ITEM FUZZ_WIRE_SOURCES ${CMAKE_SOURCE_DIR}/server/wire/session_codec.cpp)
  add_executable(decode_fuzz fuzz/decode_fuzz.cpp ${FUZZ_WIRE_SOURCES} ${FUZZ_CORE_SOURCES})
  target_include_directories(decode_fuzz PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/server/wire)
  target_link_libraries(decode_fuzz PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
  target_compile_options(decode_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(decode_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/corpus)
  add_test(NAME fuzz_decoders
           COMMAND decode_fuzz -max_total_time=30 -rss_limit_mb=2048 -timeout=10
                   ${CMAKE_BINARY_DIR}/corpus ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus)
  set_tests_properties(fuzz_decoders PROPERTIES LABELS fuzz TIMEOUT 120)
endif()
