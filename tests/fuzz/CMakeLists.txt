if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GMOPT_BUILD_FUZZERS needs clang (libFuzzer)")
endif()
add_executable(fuzz_uai fuzz_uai.cpp)
target_link_libraries(fuzz_uai PRIVATE gmopt::gmopt)
target_compile_options(fuzz_uai PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_uai PRIVATE -fsanitize=fuzzer,address,undefined)
gmopt_set_warnings(fuzz_uai)

# A short, bounded fuzzing run as a test. libFuzzer adds what it finds to its first corpus directory, so it gets a
# scratch copy of the seeds (valid samples and the broken corpus), never the source tree.
set(GMOPT_FUZZ_CORPUS "${CMAKE_CURRENT_BINARY_DIR}/corpus_uai")
file(MAKE_DIRECTORY "${GMOPT_FUZZ_CORPUS}")
file(GLOB seeds "${GMOPT_TEST_DATA_DIR}/fuzz_seeds/*" "${GMOPT_TEST_DATA_DIR}/broken_uai/*")
file(COPY ${seeds} DESTINATION "${GMOPT_FUZZ_CORPUS}")
set(GMOPT_FUZZ_SECONDS 20 CACHE STRING "Length of the fuzzing test run in seconds (scripts/fuzz.sh runs longer)")
add_test(NAME fuzz.uai_reader
  COMMAND fuzz_uai -max_total_time=${GMOPT_FUZZ_SECONDS} -rss_limit_mb=2048 -max_len=4096 -print_final_stats=1
          "${GMOPT_FUZZ_CORPUS}")
set_tests_properties(fuzz.uai_reader PROPERTIES TIMEOUT 600)
