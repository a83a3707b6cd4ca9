bl_add_module(bl_compare DEPS bl_bank bl_pipeline bl_analysis bl_synthesis bl_base nlohmann_json::nlohmann_json)
