bl_add_module(bl_scene DEPS bl_base PRIVATE_DEPS tomlplusplus::tomlplusplus)
