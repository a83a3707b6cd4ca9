# OpenImageIO for render_tests only: the tests read our EXR and PNG files back
# with an independent reader. No executable links this module (OIIO's library
# graph costs ~0.37 s of CPU per process start).
if(NOT TARGET PkgConfig::OIIO)
  find_package(PkgConfig REQUIRED)
  # OIIO's CMake config names a missing opencv4 include folder: use pkg-config.
  pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET GLOBAL OpenImageIO)
endif()
bl_add_module(bl_rtestoiio DEPS PkgConfig::OIIO ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
