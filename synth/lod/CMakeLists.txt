find_package(OpenMesh REQUIRED)
bl_add_module(bl_lod DEPS bl_base PRIVATE_DEPS OpenMeshCore OpenMeshTools)
# gcc 12 at -O1 (the ASan build's level) inlines OpenMesh's mesh constructor into
# build_lods and warns (-Wmaybe-uninitialized) on the default-constructed normals
# OpenMesh's own property vector appends: a false positive inside OpenMesh, which
# -Werror would turn into a failed build.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(lod.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
