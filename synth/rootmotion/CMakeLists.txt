bl_add_module(bl_rootmotion DEPS bl_io bl_base)
