bl_add_module(bl_segment DEPS bl_graph bl_io PRIVATE_DEPS bl_rootmotion Eigen3::Eigen)
