# OpenEXR::OpenEXR is made global by render/image (processed first).
bl_add_module(bl_rutil DEPS bl_base PRIVATE_DEPS OpenEXR::OpenEXR ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
