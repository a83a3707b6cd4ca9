bl_add_module(bl_crowd DEPS bl_scene bl_rootmotion bl_synthesis)
