// Pipeline role: tests only: an independent reader (OpenImageIO) of what render
// stage 4 writes.
// OpenImageIO as the tests' independent reader of the renderer's files.
#pragma once

#include <string>

namespace render {

/// OIIO's version and whether it can read OpenEXR and PNG (for test messages).
std::string test_reader_description();

}  // namespace render
