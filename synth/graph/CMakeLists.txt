bl_add_module(bl_graph DEPS bl_io bl_base bl_rootmotion PRIVATE_DEPS Eigen3::Eigen)
