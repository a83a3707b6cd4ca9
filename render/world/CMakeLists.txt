bl_add_module(bl_rworld DEPS bl_rcamera bl_rlight bl_io ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
