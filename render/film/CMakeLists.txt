bl_add_module(bl_film DEPS bl_integrator bl_rimage PRIVATE_DEPS nlohmann_json::nlohmann_json ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
