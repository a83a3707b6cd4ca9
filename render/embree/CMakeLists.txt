find_package(embree 3.13 REQUIRED)
set_target_properties(embree PROPERTIES IMPORTED_GLOBAL TRUE)
bl_add_module(bl_rt DEPS bl_rworld embree ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
