# quadlab_baseline_c (the hand-written C step) is defined in the top-level CMakeLists.txt: the
# baseline-equivalence tests (tests/core/baseline_equivalence_test.cpp) need it without
# Google Benchmark.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE quadlab_core quadlab_baseline_c benchmark::benchmark)
endforeach()

# N steps of one vehicle, for callgrind instruction counts (bench/callgrind_step.sh).
add_executable(step_profile ${CMAKE_CURRENT_SOURCE_DIR}/step_profile.cpp)
target_link_libraries(step_profile PRIVATE quadlab_core quadlab_baseline_c)

# Live fan-out load tool (SSE clients, REST and command latency, cost growth): docs/performance.md.
add_executable(fanout_load ${CMAKE_CURRENT_SOURCE_DIR}/fanout_load.cpp)
target_link_libraries(fanout_load PRIVATE httplib::httplib Threads::Threads)

# The numbers of docs/analysis.md (margins, poles, sine identification).
add_executable(analysis_report ${CMAKE_CURRENT_SOURCE_DIR}/analysis_report.cpp)
target_link_libraries(analysis_report PRIVATE quadlab_core)
