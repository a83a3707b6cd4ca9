bl_add_module(bl_rutil DEPS bl_base ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
