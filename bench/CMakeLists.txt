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

# alpha-expansion against gco's move construction on Kolmogorov's maxflow 3.0, when its headers are installed
# (Debian: libmaxflow-dev; scripts/setup.sh installs it). Its template code is compiled in, so nothing is linked.
find_path(GMOPT_MAXFLOW_INCLUDE_DIR maxflow.h PATH_SUFFIXES maxflow-3.0)
if(GMOPT_MAXFLOW_INCLUDE_DIR)
  gmopt_add_bench(bench_expansion_peer bench_expansion_peer.cpp)
  target_include_directories(bench_expansion_peer SYSTEM PRIVATE ${GMOPT_MAXFLOW_INCLUDE_DIR})
else()
  message(STATUS "maxflow 3.0 headers not found: bench_expansion_peer is not built")
endif()
