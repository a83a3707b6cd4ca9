# The executable links every synth module; commands register themselves.
file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(backlot-synth ${srcs})
target_include_directories(backlot-synth PRIVATE ${PROJECT_SOURCE_DIR}/synth)
bl_link_modules(backlot-synth synth)
target_link_libraries(backlot-synth PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json bl_warnings bl_opt)
bl_sanitize_target(backlot-synth cmd)
