bl_add_module(bl_sample DEPS bl_io PRIVATE_DEPS bl_base)
