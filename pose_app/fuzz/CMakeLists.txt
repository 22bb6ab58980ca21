# libFuzzer targets for pose_app's readers (GMOPT_BUILD_FUZZERS, clang): PLY, depth and colour PNG, the BOP JSON
# files, results CSV, forest files and prediction files. pose_core's reader sources are built with coverage for them
# (-fsanitize=fuzzer-no-link, set in pose_app/CMakeLists.txt). Each gets a short bounded run as a test; for long
# runs, scripts/fuzz.sh.
add_executable(pose_fuzz_seeds make_seeds.cpp)
target_link_libraries(pose_fuzz_seeds PRIVATE pose_core)
gmopt_set_warnings(pose_fuzz_seeds)

set(POSE_FUZZ_SECONDS 6 CACHE STRING "Length of each pose reader's fuzzing test run in seconds (scripts/fuzz.sh runs longer)")
set(POSE_FUZZ_SEEDS "${CMAKE_CURRENT_BINARY_DIR}/seeds")
add_test(NAME fuzz.pose_seeds COMMAND pose_fuzz_seeds "${POSE_FUZZ_SEEDS}")
set_tests_properties(fuzz.pose_seeds PROPERTIES FIXTURES_SETUP pose_fuzz_seeds)

foreach(reader ply depth_png rgb_png results_csv forest prediction bop_json)
  string(TOUPPER "${reader}" upper)
  add_executable(fuzz_${reader} fuzz_readers.cpp)
  target_compile_definitions(fuzz_${reader} PRIVATE POSE_FUZZ_${upper})
  target_link_libraries(fuzz_${reader} PRIVATE pose_core)
  target_compile_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer,address,undefined)
  gmopt_set_warnings(fuzz_${reader})
  # libFuzzer adds what it finds to its first corpus folder: a scratch one, then the seeds and the regression files.
  set(corpus "${CMAKE_CURRENT_BINARY_DIR}/corpus_${reader}")
  file(MAKE_DIRECTORY "${corpus}")
  set(regressions "${CMAKE_CURRENT_SOURCE_DIR}/regressions/${reader}")
  set(inputs "${corpus}" "${POSE_FUZZ_SEEDS}/${reader}")
  if(EXISTS "${regressions}")
    list(APPEND inputs "${regressions}")
  endif()
  add_test(NAME fuzz.${reader}
    COMMAND fuzz_${reader} -max_total_time=${POSE_FUZZ_SECONDS} -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1
            ${inputs})
  set_tests_properties(fuzz.${reader} PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED pose_fuzz_seeds)
endforeach()
