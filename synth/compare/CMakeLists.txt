bl_add_module(bl_compare DEPS bl_pipeline bl_analysis bl_synthesis bl_base PRIVATE_DEPS nlohmann_json::nlohmann_json)
