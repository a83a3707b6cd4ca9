bl_add_module(bl_base DEPS Threads::Threads PRIVATE_DEPS TBB::tbb)
# base/version.h carries project(VERSION) into the code (--version, EXR headers).
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/base/version.h @ONLY)
target_include_directories(bl_base PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
