bl_add_module(bl_segment DEPS bl_io PRIVATE_DEPS Eigen3::Eigen)
