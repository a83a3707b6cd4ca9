// Reading back what the renderer wrote, for the tests that run backlot-render.
#pragma once

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

namespace bltest {

/// Every channel of every pixel of an image file, as float; empty (and a
/// failed expectation) when it cannot be opened.
inline std::vector<float> exr_pixels(const std::filesystem::path& exr) {
    auto in = OIIO::ImageInput::open(exr.string());
    EXPECT_TRUE(in) << exr;
    if (!in) return {};
    const auto& spec = in->spec();
    std::vector<float> px(size_t(spec.width) * spec.height * spec.nchannels);
    in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data());
    return px;
}

}  // namespace bltest
