# Drive simulator tests (sim/ and host/hddsim/). GTest is found by tests/CMakeLists.txt.
if(NOT TARGET hddservo_sim)
  return()
endif()
add_executable(sim_tests
  test_params.cpp
  test_linear_model.cpp
  test_plant.cpp
  test_convergence.cpp
  test_sensor.cpp
  test_frf.cpp
  test_hysteresis.cpp
  test_population.cpp
)
target_link_libraries(sim_tests PRIVATE hddservo_sim GTest::gtest_main)
target_compile_definitions(sim_tests PRIVATE HDDSERVO_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}"
                                             HDDSERVO_PRESET_SOURCE_DIR="${PROJECT_SOURCE_DIR}/sim/presets")
gtest_discover_tests(sim_tests TEST_PREFIX "sim." DISCOVERY_TIMEOUT 60)

# The NN law's friction learning in closed loop on the plant (needs the firmware core and the loop).
if(TARGET hddservo_loop)
  add_executable(learning_tests test_learning.cpp)
  target_link_libraries(learning_tests PRIVATE hddservo_loop GTest::gtest_main)
  gtest_discover_tests(learning_tests TEST_PREFIX "sim." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  # 60 s on the population's corner drives: release builds only (label long, run by scripts/test).
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    add_executable(learning_long_tests test_learning.cpp)
    target_link_libraries(learning_long_tests PRIVATE hddservo_loop GTest::gtest_main)
    target_compile_definitions(learning_long_tests PRIVATE HDDSERVO_LEARNING_LONG)
    add_test(NAME sim.learning_long COMMAND learning_long_tests --gtest_filter=FrictionLearningLong.*)
    set_tests_properties(sim.learning_long PROPERTIES LABELS long TIMEOUT 1800)
  endif()
endif()

if(TARGET hddsim_lib)
  # The tool end to end: good and bad inputs, exit codes, nothing half-written. (Its CSV reader and
  # atomic output are hostlib's: tests/host/test_host_files.cpp.)
  add_test(NAME hddsim.cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hddsim_cli_test.sh $<TARGET_FILE:hddsim>
           ${CMAKE_SOURCE_DIR}/sim/presets ${CMAKE_CURRENT_BINARY_DIR}/cli)
endif()
