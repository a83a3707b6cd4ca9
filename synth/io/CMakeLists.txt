find_package(TinyGLTF REQUIRED)
bl_add_module(bl_io DEPS bl_base PRIVATE_DEPS TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
