#include "integrator/bsdf.h"

#include <algorithm>
#include <cmath>

namespace render {
namespace {

constexpr float GLOSSY_SPEC_PROB = 0.5f;

inline Vec3 cosine_hemisphere(float u1, float u2) {
    float r = std::sqrt(u1), sp, cp;
    sincos_turns(u2, sp, cp);
    return {r * cp, r * sp, std::sqrt(std::max(0.0f, 1 - u1))};
}

inline float ggx_alpha(const Material& m) { return std::max(1e-3f, m.roughness * m.roughness); }

inline float ggx_d(float cos_h, float a2) {
    float t = cos_h * cos_h * (a2 - 1) + 1;
    return a2 / (PI * t * t);
}

inline float smith_g1(float cos_t, float a2) {
    float c2 = cos_t * cos_t;
    float tan2 = std::max(0.0f, 1 - c2) / std::max(c2, 1e-12f);
    return 2.0f / (1.0f + std::sqrt(1.0f + a2 * tan2));
}

Color glossy_eval(const Material& m, Color albedo, Vec3 wo, Vec3 wi, float& pdf) {
    pdf = 0;
    if (wi.z <= 0 || wo.z <= 0) return {};
    float a2 = ggx_alpha(m);
    a2 *= a2;
    Vec3 h = normalize(wo + wi);
    float d = ggx_d(h.z, a2);
    float oh = std::max(1e-6f, dot(wo, h));
    float fresnel = m.specular + (1 - m.specular) * std::pow(1 - std::min(1.0f, dot(wi, h)), 5.0f);
    float spec = d * smith_g1(wo.z, a2) * smith_g1(wi.z, a2) * fresnel / (4 * wo.z);
    Color diff = albedo * ((1 - m.specular) * INV_PI * wi.z);
    pdf = (1 - GLOSSY_SPEC_PROB) * wi.z * INV_PI + GLOSSY_SPEC_PROB * d * h.z / (4 * oh);
    return diff + Color{spec};
}

}  // namespace

Color bsdf_eval(const Material& m, Color albedo, Vec3 wo, Vec3 wi, float& pdf) {
    switch (m.type) {
        case MaterialType::diffuse:
            if (wi.z <= 0) {
                pdf = 0;
                return {};
            }
            pdf = wi.z * INV_PI;
            return albedo * (wi.z * INV_PI);
        case MaterialType::thin: {
            float t = m.transmission, c = std::abs(wi.z) * INV_PI;
            float w = wi.z > 0 ? 1 - t : t;
            pdf = w * c;
            return albedo * (w * c);
        }
        case MaterialType::glossy:
            return glossy_eval(m, albedo, wo, wi, pdf);
    }
    pdf = 0;
    return {};
}

BsdfSample bsdf_sample(const Material& m, Color albedo, Vec3 wo, float u_lobe, float u1, float u2) {
    BsdfSample s;
    switch (m.type) {
        case MaterialType::diffuse:
            s.wi = cosine_hemisphere(u1, u2);
            s.pdf = s.wi.z * INV_PI;
            s.weight = albedo;
            return s;
        case MaterialType::thin: {
            s.wi = cosine_hemisphere(u1, u2);
            bool through = u_lobe < m.transmission;
            if (through) s.wi.z = -s.wi.z;
            s.pdf = (through ? m.transmission : 1 - m.transmission) * std::abs(s.wi.z) * INV_PI;
            // Side chosen in proportion to its share: the weight is the albedo exactly.
            s.weight = albedo;
            return s;
        }
        case MaterialType::glossy: {
            if (u_lobe < GLOSSY_SPEC_PROB) {
                float a2 = ggx_alpha(m);
                a2 *= a2;
                float cos_h = std::sqrt((1 - u1) / std::max(1e-12f, 1 + (a2 - 1) * u1));
                float sin_h = std::sqrt(std::max(0.0f, 1 - cos_h * cos_h)), phi = 2 * PI * u2;
                Vec3 h{sin_h * std::cos(phi), sin_h * std::sin(phi), cos_h};
                s.wi = h * (2 * dot(wo, h)) - wo;
            } else {
                s.wi = cosine_hemisphere(u1, u2);
            }
            float pdf;
            Color f = glossy_eval(m, albedo, wo, s.wi, pdf);
            if (pdf <= 0) return BsdfSample{};
            s.pdf = pdf;
            s.weight = f / pdf;
            return s;
        }
    }
    return s;
}

}  // namespace render
