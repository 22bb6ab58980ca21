# pose_app: a small library (BOP data, meshes, images, metrics, evaluation) and the pose_app program, using gmopt
# through its public headers only.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(PNG REQUIRED)
find_package(CLI11 REQUIRED)

# Sources grouped by concern: data (BOP files, meshes, images), geometry (depth, rendering, registration),
# learning (the forest, its training scenes, predictors), pipeline (the estimators), evaluation (metrics, runs).
add_library(pose_core STATIC
  src/data/backgrounds.cpp src/data/bop.cpp src/data/frame.cpp src/data/image.cpp src/data/mesh.cpp src/data/ply.cpp src/data/results.cpp
  src/geometry/depth.cpp src/geometry/registration.cpp src/geometry/render.cpp src/geometry/resting_poses.cpp src/geometry/symmetry.cpp src/geometry/shape_symmetry.cpp
  src/learning/composite.cpp src/learning/forest.cpp src/learning/forest_training.cpp src/learning/predictor.cpp src/learning/sensor.cpp
  src/learning/synth.cpp
  src/pipeline/colour_match.cpp src/pipeline/crf.cpp src/pipeline/estimator.cpp src/pipeline/inlier_growth.cpp src/pipeline/ransac.cpp
  src/evaluation/evaluation.cpp src/evaluation/experiment.cpp src/evaluation/metrics.cpp src/evaluation/overlay.cpp
  src/evaluation/render_truth.cpp)
target_include_directories(pose_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include" PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(pose_core PUBLIC gmopt::gmopt Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json PNG::PNG)
gmopt_set_warnings(pose_core)
# The program is built where it runs (the README's commands), so by default for this machine's vector units: the
# CRF's message passing and the forest's per-pixel work are the hot loops. OFF for a portable binary.
option(POSE_NATIVE "Build pose_core and pose_app with -march=native" ON)
if(POSE_NATIVE)
  target_compile_options(pose_core PUBLIC -march=native -fno-math-errno)
endif()

add_executable(pose_app app/main.cpp)
target_link_libraries(pose_app PRIVATE pose_core CLI11::CLI11 nlohmann_json::nlohmann_json)
gmopt_set_warnings(pose_app)

if(GMOPT_BUILD_FUZZERS)
  # libFuzzer's coverage feedback on the readers' sources only (the BOP files, meshes, images, results, forest and
  # prediction files): the rest of pose_core, training and the estimators, then runs in every sanitizer test
  # without a hook on each branch and comparison.
  set_source_files_properties(
    src/data/backgrounds.cpp src/data/bop.cpp src/data/frame.cpp src/data/image.cpp src/data/mesh.cpp src/data/ply.cpp
    src/data/results.cpp src/learning/forest.cpp src/learning/predictor.cpp
    PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
  add_subdirectory(fuzz)
endif()
if(GMOPT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(GMOPT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
