bl_add_module(bl_bank DEPS bl_pipeline bl_base PRIVATE_DEPS bl_lod)
