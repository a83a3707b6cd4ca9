bl_add_module(bl_rbatch DEPS bl_film ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
