find_package(benchmark REQUIRED)

# The reference figures we compare against were taken with -O3 -march=native; the benchmarks are built the same way
# (only these programs: the library target carries no such flag).
option(GMOPT_BENCH_NATIVE "Build the benchmarks with -march=native" ON)

function(gmopt_add_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE gmopt::gmopt benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE GMOPT_SHARED_DATA_DIR="${GMOPT_SHARED_DATA_DIR}")
  gmopt_set_warnings(${name})
  if(GMOPT_BENCH_NATIVE)
    target_compile_options(${name} PRIVATE -march=native -fno-math-errno)
  endif()
endfunction()

gmopt_add_bench(bench_io_icm bench_io_icm.cpp)
gmopt_add_bench(bench_trws bench_trws.cpp)
gmopt_add_bench(bench_qpbo bench_qpbo.cpp)
gmopt_add_bench(bench_moves bench_moves.cpp)
