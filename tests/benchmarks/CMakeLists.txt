# Google Benchmark programs: measured by hand or by scripts, never part of the pass/fail ctest run.
find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(bench_source ${bench_sources})
  get_filename_component(bench_name ${bench_source} NAME_WE)
  add_executable(${bench_name} ${bench_source})
  target_link_libraries(${bench_name} PRIVATE breakup::campaign benchmark::benchmark_main breakup_warnings breakup_fp)
  target_compile_definitions(${bench_name} PRIVATE BREAKUP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
