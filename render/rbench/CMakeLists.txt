# backlot-render-bench: per-frame scene update timings (evaluate + BVH), not a test.
add_executable(backlot-render-bench ${CMAKE_CURRENT_SOURCE_DIR}/scene_update_bench.cpp)
target_link_libraries(backlot-render-bench PRIVATE bl_integrator bl_sample bl_warnings bl_opt)
