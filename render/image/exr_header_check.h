// A walk of an OpenEXR header before OpenEXR reads it. Debian's OpenEXR 3.1
// allocates what a header claims before it compares the claim with the file
// (fuzz findings: an opaque attribute of "1.7 GB" in a 1 KB file; a channel
// list that reads past its declared size and so makes the next attribute's size
// out of string bytes), and sizes its offset table and tile buffers from the
// data window and tile description. Files our own writer and other tools make
// always pass.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace render {

/// "" when the header of the single-part EXR at `path` is safe to hand to
/// OpenEXR: every attribute fits in the file and has the size its type has
/// (so OpenEXR's reading stays in step with the declared sizes), the channel
/// list ends where it says, stringvector and preview contents fit, the data
/// window and a tile are at most `max_pixels`. Else what is wrong, in words.
std::string exr_header_problem(const std::filesystem::path& path, int64_t max_pixels);

}  // namespace render
