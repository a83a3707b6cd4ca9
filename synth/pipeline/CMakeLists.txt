bl_add_module(bl_pipeline DEPS bl_scene bl_crowd bl_analysis bl_synthesis bl_sample bl_io bl_base PRIVATE_DEPS nlohmann_json::nlohmann_json)
