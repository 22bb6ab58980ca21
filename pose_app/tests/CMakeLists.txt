find_package(GTest REQUIRED)

# A test executable of the pose application: linked with pose_core and gtest_main, told where the shared data and
# the pose_app program are, its tests discovered one by one.
function(pose_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pose_core GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(${name} PRIVATE
    GMOPT_SHARED_DATA_DIR="${GMOPT_SHARED_DATA_DIR}" POSE_APP_EXE="$<TARGET_FILE:pose_app>")
  add_dependencies(${name} pose_app)
  gmopt_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

pose_add_test(test_pose_data test_pose_data.cpp test_pose_geometry.cpp test_pose_symmetry.cpp)
pose_add_test(test_pose_pipeline test_pose_pipeline.cpp)
pose_add_test(test_pose_forest test_pose_forest.cpp)
pose_add_test(test_pose_training test_pose_training.cpp)
pose_add_test(test_pose_datasets test_pose_datasets.cpp)
target_include_directories(test_pose_data PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../src")
target_include_directories(test_pose_training PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../src")
target_include_directories(test_pose_forest PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../src")
