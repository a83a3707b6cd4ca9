# libpng for the PNG codec (the renderer's too): made global, so that
# render/image finds this target instead of defining its own.
find_package(PNG REQUIRED)
get_target_property(png_global PNG::PNG IMPORTED_GLOBAL)
if(NOT png_global)
  set_target_properties(PNG::PNG PROPERTIES IMPORTED_GLOBAL TRUE)
endif()
bl_add_module(bl_analysis DEPS bl_graph bl_segment bl_io bl_base PRIVATE_DEPS PNG::PNG ZLIB::ZLIB)
