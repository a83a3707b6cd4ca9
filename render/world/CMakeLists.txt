bl_add_module(bl_rworld DEPS bl_rcamera bl_rlight bl_io PRIVATE_DEPS bl_rimage ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
