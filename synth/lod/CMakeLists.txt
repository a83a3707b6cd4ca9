find_package(OpenMesh REQUIRED)
bl_add_module(bl_lod DEPS bl_base PRIVATE_DEPS OpenMeshCore OpenMeshTools)
