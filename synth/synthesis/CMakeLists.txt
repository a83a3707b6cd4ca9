bl_add_module(bl_synthesis DEPS bl_io bl_rootmotion)
