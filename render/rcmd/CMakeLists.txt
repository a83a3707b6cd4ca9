# backlot-render: thin driver over the render modules (not a module itself).
file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(backlot-render ${srcs})
target_link_libraries(backlot-render PRIVATE bl_rbridge bl_rbatch bl_film bl_integrator bl_io CLI11::CLI11 bl_warnings bl_opt)
bl_sanitize_target(backlot-render cmd)
