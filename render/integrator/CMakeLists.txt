bl_add_module(bl_integrator DEPS bl_rt ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
