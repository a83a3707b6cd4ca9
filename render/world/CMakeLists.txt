if(NOT TARGET PkgConfig::OIIO)
  find_package(PkgConfig REQUIRED)
  # OIIO's CMake config names a missing opencv4 include folder: use pkg-config.
  pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET GLOBAL OpenImageIO)
endif()
bl_add_module(bl_rworld DEPS bl_rcamera bl_rlight bl_io PRIVATE_DEPS PkgConfig::OIIO ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
