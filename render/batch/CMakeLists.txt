bl_add_module(bl_rbatch DEPS bl_film PRIVATE_DEPS bl_rimage ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
