if(NOT TARGET PkgConfig::OIIO)
  find_package(PkgConfig REQUIRED)
  # OIIO's CMake config names a missing opencv4 include folder: use pkg-config.
  pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET GLOBAL OpenImageIO)
endif()
bl_add_module(bl_film DEPS bl_integrator PkgConfig::OIIO PRIVATE_DEPS nlohmann_json::nlohmann_json ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
