find_package(GTest REQUIRED)
include(GoogleTest)

# Tests find fixtures and the real clips beside the checkout (skipped when absent).
set(BL_TEST_DEFS
  BL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  BL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  BL_BIN_DIR="${CMAKE_BINARY_DIR}/bin")

get_property(synth_modules GLOBAL PROPERTY BL_SYNTH_MODULES)
file(GLOB synth_test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/synth/*.cpp)
add_executable(synth_tests ${synth_test_srcs})
target_include_directories(synth_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(synth_tests PRIVATE ${BL_TEST_DEFS})
target_link_libraries(synth_tests PRIVATE ${synth_modules} GTest::gtest_main nlohmann_json::nlohmann_json ZLIB::ZLIB bl_warnings)
add_dependencies(synth_tests backlot-synth backlot-render)  # compare --render runs backlot-render
gtest_discover_tests(synth_tests DISCOVERY_TIMEOUT 60)

file(GLOB render_test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp)
if(render_test_srcs)
  get_property(render_modules GLOBAL PROPERTY BL_RENDER_MODULES)
  add_executable(render_tests ${render_test_srcs})
  target_include_directories(render_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(render_tests PRIVATE ${BL_TEST_DEFS})
  target_link_libraries(render_tests PRIVATE ${render_modules} ${synth_modules} GTest::gtest_main nlohmann_json::nlohmann_json bl_warnings)
  if(TARGET backlot-render)
    add_dependencies(render_tests backlot-render)
  endif()
  # Label "render": scripts/test reruns these under each Embree ISA the CPU has.
  gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS render)
endif()

# A real single-node Slurm cluster (skips without root or Slurm).
add_test(NAME Slurm.ArrayRenderMatchesLocalResumesAndStopsOnBadScene
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(Slurm.ArrayRenderMatchesLocalResumesAndStopsOnBadScene PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 600 RESOURCE_LOCK slurm RUN_SERIAL TRUE)
add_test(NAME Nightly.BatchReportsFailuresAndResumes COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/nightly/test_nightly.sh)
set_tests_properties(Nightly.BatchReportsFailuresAndResumes PROPERTIES TIMEOUT 300)
add_subdirectory(quality)  # backlot-quality-walkers (scripts/quality_walkers)
