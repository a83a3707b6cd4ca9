#include "testoiio/oiio_reader.h"

#include <OpenImageIO/imageio.h>

namespace render {

std::string test_reader_description() {
    return std::string("OpenImageIO ") + OIIO_VERSION_STRING +
           " (exr: " + (OIIO::is_imageio_format_name("openexr") ? "yes" : "no") + ")";
}

}  // namespace render
