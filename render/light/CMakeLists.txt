bl_add_module(bl_rlight DEPS bl_rutil PRIVATE_DEPS bl_rimage ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
