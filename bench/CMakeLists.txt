# The hand-written C baseline of the PID/ADRC step (issue 6): plain C, -O2, no quadlab code.
add_library(quadlab_baseline_c STATIC ${CMAKE_CURRENT_SOURCE_DIR}/baseline_c.c)
target_include_directories(quadlab_baseline_c PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(quadlab_baseline_c PRIVATE -O2)
set_target_properties(quadlab_baseline_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_link_libraries(quadlab_baseline_c PUBLIC m)

file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE quadlab_core quadlab_baseline_c benchmark::benchmark)
endforeach()

# The C baseline and the C++ controller fly the same paper-4.1 trajectory: without this the
# side-by-side numbers compare different work.
find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(baseline_equivalence_test ${CMAKE_CURRENT_SOURCE_DIR}/baseline_equivalence_test.cpp)
target_link_libraries(baseline_equivalence_test PRIVATE quadlab_core quadlab_baseline_c
                                                        GTest::gtest_main)
gtest_discover_tests(baseline_equivalence_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)

# N steps of one vehicle, for callgrind instruction counts (bench/callgrind_step.sh).
add_executable(step_profile ${CMAKE_CURRENT_SOURCE_DIR}/step_profile.cpp)
target_link_libraries(step_profile PRIVATE quadlab_core quadlab_baseline_c)

# Live fan-out load tool (SSE clients, REST and command latency, cost growth): docs/performance.md.
add_executable(fanout_load ${CMAKE_CURRENT_SOURCE_DIR}/fanout_load.cpp)
target_link_libraries(fanout_load PRIVATE httplib::httplib Threads::Threads)
