bl_add_module(bl_analysis DEPS bl_graph bl_segment bl_io bl_base PRIVATE_DEPS ZLIB::ZLIB)
