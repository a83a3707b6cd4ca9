// Material scattering in the local shading frame (n = +z on the side of wo).
// eval returns f * |cos(wi)| and the sampling pdf (solid angle).
#pragma once

#include "world/render_scene.h"

namespace render {

struct BsdfSample {
    Vec3 wi;
    Color weight;   ///< f * |cos| / pdf
    float pdf = 0;  ///< 0 = no sample
};

Color bsdf_eval(const Material& m, Color albedo, Vec3 wo, Vec3 wi, float& pdf);
BsdfSample bsdf_sample(const Material& m, Color albedo, Vec3 wo, float u_lobe, float u1, float u2);

}  // namespace render
