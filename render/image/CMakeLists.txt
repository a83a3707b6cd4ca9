# Image files without OpenImageIO: PNG (libpng), JPEG (libjpeg), OpenEXR. OIIO's
# plugin graph (262 shared libraries) costs ~0.37 s of CPU at every process
# start; these three cost nothing measurable.
find_package(OpenEXR REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
# Other folders link these through bl_rimage: make the imported targets that
# this folder defined global (ones found elsewhere first are left alone).
get_property(local_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(t IN LISTS local_imported)
  get_target_property(global ${t} IMPORTED_GLOBAL)
  if(NOT global)
    set_target_properties(${t} PROPERTIES IMPORTED_GLOBAL TRUE)
  endif()
endforeach()
bl_add_module(bl_rimage DEPS bl_base OpenEXR::OpenEXR PRIVATE_DEPS PNG::PNG JPEG::JPEG ROOT ${PROJECT_SOURCE_DIR}/render KIND render)
