bl_add_module(bl_base DEPS Threads::Threads PRIVATE_DEPS TBB::tbb)
