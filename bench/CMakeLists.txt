find_package(benchmark REQUIRED)

function(gmopt_add_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE gmopt::gmopt benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE GMOPT_SHARED_DATA_DIR="${GMOPT_SHARED_DATA_DIR}")
  gmopt_set_warnings(${name})
endfunction()

gmopt_add_bench(bench_io_icm bench_io_icm.cpp)
