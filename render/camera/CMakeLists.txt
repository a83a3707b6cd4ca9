bl_add_module(bl_rcamera DEPS bl_rutil ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
