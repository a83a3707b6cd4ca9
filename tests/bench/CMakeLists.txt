# Benchmarks (never part of ctest): scripts/bench runs them.
find_package(benchmark REQUIRED)
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(backlot-bench ${bench_srcs})
target_include_directories(backlot-bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
bl_link_modules(backlot-bench render)
target_link_libraries(backlot-bench PRIVATE benchmark::benchmark benchmark::benchmark_main bl_warnings bl_opt)
# Fixture folders as absolute paths: __FILE__ is not one under ccache's base_dir.
target_compile_definitions(backlot-bench PRIVATE
  BL_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data"
  BL_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
