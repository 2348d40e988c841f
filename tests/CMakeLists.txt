find_package(GTest REQUIRED)
include(GoogleTest)

# Core tests: tests/core/*.cpp, no server, no sockets.
file(GLOB CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_executable(core_tests ${CORE_TEST_SOURCES})
target_link_libraries(core_tests PRIVATE quadlab_core GTest::gtest_main)
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)

# Server tests: tests/server/*.cpp, in-process server on a free port.
file(GLOB SERVER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/server/*.cpp)
if(SERVER_TEST_SOURCES)
  add_executable(server_tests ${SERVER_TEST_SOURCES})
  target_link_libraries(server_tests PRIVATE quadlab_server GTest::gtest_main)
  gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server)
endif()

# Browser tests: playwright-core + Debian's chromium, run only when both are installed.
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/browser/run.mjs)
  add_test(NAME browser
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/run.mjs
                   --quadlab $<TARGET_FILE:quadlab> --web-root ${CMAKE_SOURCE_DIR}/web
                   --artifacts ${CMAKE_BINARY_DIR}/artifacts)
  set_tests_properties(browser PROPERTIES LABELS browser TIMEOUT 300)
endif()
