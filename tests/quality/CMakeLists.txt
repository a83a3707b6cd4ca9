# Walker quality table (scripts/quality_walkers): never part of ctest.
add_executable(backlot-quality-walkers walkers_quality.cpp)
bl_link_modules(backlot-quality-walkers synth)
target_link_libraries(backlot-quality-walkers PRIVATE bl_warnings bl_opt)
