// A 5×7 bitmap font, so that synth's pictures (report strips) carry labels
// without a font library. Upper-case letters (lower case is drawn as upper),
// digits and a little punctuation; anything else draws as a blank.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "analysis/png.h"

namespace synth {

/// Width in pixels of `text` drawn at `scale` (6 columns per glyph, no trailing gap).
int text_width(std::string_view text, int scale = 1);
inline int text_height(int scale = 1) { return 7 * scale; }

/// Draw `text` with its top-left corner at (x, y); pixels outside the image are skipped.
void draw_text(RgbImage& image, int x, int y, std::string_view text, std::array<uint8_t, 3> color, int scale = 1);

}  // namespace synth
