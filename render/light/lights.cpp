#include "light/lights.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "base/error.h"
#include "image/image_io.h"

namespace render {

using synth::Exit;
using synth::fail;
using synth::FileLoc;

Vec3 latlong_direction(float u, float v) {
    float phi = (u - 0.5f) * 2 * PI, theta = v * PI;
    float st = std::sin(theta);
    return {st * std::sin(phi), std::cos(theta), -st * std::cos(phi)};
}

void latlong_uv(Vec3 d, float& u, float& v) {
    u = 0.5f + std::atan2(d.x, -d.z) / (2 * PI);
    v = std::acos(std::clamp(d.y, -1.0f, 1.0f)) / PI;
    u = std::clamp(u, 0.0f, 0.99999994f);
    v = std::clamp(v, 0.0f, 0.99999994f);
}

// ---- sun ---------------------------------------------------------------------

Sun::Sun(const SunDesc& desc) {
    m_enabled = desc.enabled && max_component(desc.irradiance) > 0;
    m_frame = Frame::from_normal(normalize(desc.direction));
    double half = 0.5 * std::max(1e-3, double(desc.angular_diameter_deg)) * M_PI / 180.0;
    // 1 - cos computed stably for tiny angles.
    double one_minus_cos = 2.0 * std::sin(0.5 * half) * std::sin(0.5 * half);
    double solid_angle = 2.0 * M_PI * one_minus_cos;
    m_cos_max = static_cast<float>(1.0 - one_minus_cos);
    m_pdf = static_cast<float>(1.0 / solid_angle);
    m_irradiance = desc.irradiance;
    m_radiance = desc.irradiance * m_pdf;
}

Vec3 Sun::sample(float u1, float u2, float& pdf) const {
    float cos_t = 1.0f - u1 * (1.0f - m_cos_max);
    float sin_t = std::sqrt(std::max(0.0f, 1.0f - cos_t * cos_t));
    float sp, cp;
    sincos_turns(u2, sp, cp);
    pdf = m_pdf;
    return m_frame.to_world({sin_t * cp, sin_t * sp, cos_t});
}

// ---- Preetham sky ---------------------------------------------------------------

namespace {
struct Perez {
    float A, B, C, D, E;
    float f(float cos_theta, float gamma) const {
        float cg = std::cos(gamma);
        return (1 + A * std::exp(B / std::max(cos_theta, 0.01f))) * (1 + C * std::exp(D * gamma) + E * cg * cg);
    }
};
}  // namespace

Color preetham_sky(Vec3 dir, Vec3 sun, float T) {
    // Coefficients from Preetham, Shirley, Smits 1999 (appendix A.2).
    Perez pY{0.1787f * T - 1.4630f, -0.3554f * T + 0.4275f, -0.0227f * T + 5.3251f, 0.1206f * T - 2.5771f,
             -0.0670f * T + 0.3703f};
    Perez px{-0.0193f * T - 0.2592f, -0.0665f * T + 0.0008f, -0.0004f * T + 0.2125f, -0.0641f * T - 0.8989f,
             -0.0033f * T + 0.0452f};
    Perez py{-0.0167f * T - 0.2608f, -0.0950f * T + 0.0092f, -0.0079f * T + 0.2102f, -0.0441f * T - 1.6537f,
             -0.0109f * T + 0.0529f};
    // The model is only defined with the sun above the horizon.
    float ts = std::acos(std::clamp(sun.y, 0.02f, 1.0f));
    float ts2 = ts * ts, ts3 = ts2 * ts;
    float chi = (4.0f / 9.0f - T / 120.0f) * (PI - 2 * ts);
    float Yz = (4.0453f * T - 4.9710f) * std::tan(chi) - 0.2155f * T + 2.4192f;
    float xz = T * T * (0.00166f * ts3 - 0.00375f * ts2 + 0.00209f * ts) +
               T * (-0.02903f * ts3 + 0.06377f * ts2 - 0.03202f * ts + 0.00394f) +
               (0.11693f * ts3 - 0.21196f * ts2 + 0.06052f * ts + 0.25886f);
    float yz = T * T * (0.00275f * ts3 - 0.00610f * ts2 + 0.00317f * ts) +
               T * (-0.04214f * ts3 + 0.08970f * ts2 - 0.04153f * ts + 0.00516f) +
               (0.15346f * ts3 - 0.26756f * ts2 + 0.06670f * ts + 0.26688f);
    // Below the horizon: the horizon's colour, dimmed (a ground plane usually hides it).
    float below = 1.0f;
    Vec3 d = dir;
    if (d.y < 0.001f) {
        below = 0.5f;
        d = normalize(Vec3{d.x, 0.001f, d.z});
    }
    float cos_t = d.y;
    float gamma = std::acos(std::clamp(dot(d, Vec3{sun.x, std::max(sun.y, 0.02f), sun.z}), -1.0f, 1.0f));
    float Y = std::max(0.0f, Yz * pY.f(cos_t, gamma) / pY.f(1.0f, ts));
    float x = xz * px.f(cos_t, gamma) / px.f(1.0f, ts);
    float y = yz * py.f(cos_t, gamma) / py.f(1.0f, ts);
    if (!(y > 1e-4f)) return {};
    float X = x / y * Y, Z = (1 - x - y) / y * Y;
    Color rgb{3.2406f * X - 1.5372f * Y - 0.4986f * Z, -0.9689f * X + 1.8758f * Y + 0.0415f * Z,
              0.0557f * X - 0.2040f * Y + 1.0570f * Z};
    rgb = Color{std::max(0.0f, rgb.x), std::max(0.0f, rgb.y), std::max(0.0f, rgb.z)};
    return rgb * below;
}

// ---- environment -------------------------------------------------------------

Environment Environment::build(const EnvironmentDesc& desc, const SunDesc& sun_desc) {
    Environment env;
    env.m_kind = desc.kind;
    env.m_rotation = desc.map_rotation_deg * PI / 180.0f;
    switch (desc.kind) {
        case EnvironmentDesc::Kind::none:
            return env;
        case EnvironmentDesc::Kind::constant:
            env.m_constant = desc.constant;
            env.m_mean = luminance(desc.constant);
            if (!(max_component(desc.constant) > 0)) env.m_kind = EnvironmentDesc::Kind::none;
            return env;
        case EnvironmentDesc::Kind::sky: {
            env.m_w = 256, env.m_h = 128;
            env.m_pixels.resize(size_t(env.m_w) * env.m_h);
            Vec3 sun = normalize(sun_desc.direction);
            for (int j = 0; j < env.m_h; ++j)
                for (int i = 0; i < env.m_w; ++i) {
                    Vec3 d = latlong_direction((i + 0.5f) / env.m_w, (j + 0.5f) / env.m_h);
                    env.m_pixels[size_t(j) * env.m_w + i] = preetham_sky(d, sun, desc.turbidity) * desc.sky_scale;
                }
            env.m_rotation = 0;
            break;
        }
        case EnvironmentDesc::Kind::map: {
            FileLoc loc{desc.map_path};
            if (!std::filesystem::exists(desc.map_path)) fail(Exit::no_input, loc, "environment map not found");
            // Only flat OpenEXR (deep and multi-part files are refused by the reader).
            RgbfImage img = read_exr_rgb(desc.map_path, desc.max_map_pixels);
            env.m_w = img.width, env.m_h = img.height;
            env.m_pixels.resize(size_t(env.m_w) * env.m_h);
            for (size_t i = 0; i < env.m_pixels.size(); ++i) {
                Color c{img.rgb[i * 3], img.rgb[i * 3 + 1], img.rgb[i * 3 + 2]};
                // Negative or non-finite texels would poison every pixel they light.
                for (int a = 0; a < 3; ++a)
                    if (!std::isfinite(c[a]) || c[a] < 0) c[a] = 0;
                env.m_pixels[i] = c * desc.map_scale;
            }
            break;
        }
    }
    env.build_tables();
    return env;
}

void Environment::build_tables() {
    m_row_cdf.assign(m_h + 1, 0.0f);
    m_col_cdf.assign(size_t(m_h) * (m_w + 1), 0.0f);
    double total = 0, mean = 0;
    for (int j = 0; j < m_h; ++j) {
        float st = std::sin(PI * (j + 0.5f) / m_h);
        float* cdf = &m_col_cdf[size_t(j) * (m_w + 1)];
        double row = 0;
        for (int i = 0; i < m_w; ++i) {
            float l = luminance(m_pixels[size_t(j) * m_w + i]);
            mean += double(l) * st;
            row += double(l) + 1e-6;  // keep every texel reachable
            cdf[i + 1] = static_cast<float>(row);
        }
        for (int i = 1; i <= m_w; ++i) cdf[i] /= static_cast<float>(row);
        cdf[m_w] = 1.0f;
        total += row * st;
        m_row_cdf[j + 1] = static_cast<float>(total);
    }
    for (int j = 1; j <= m_h; ++j) m_row_cdf[j] /= static_cast<float>(total);
    m_row_cdf[m_h] = 1.0f;
    // Mean over the sphere: sum l sin(theta) dtheta dphi / 4pi.
    m_mean = static_cast<float>(mean * (PI / m_h) * (2 * PI / m_w) / (4 * PI));
}

namespace {
inline Vec3 rotate_y(Vec3 d, float a) {
    float c = std::cos(a), s = std::sin(a);
    return {c * d.x + s * d.z, d.y, -s * d.x + c * d.z};
}
// Index k with cdf[k] <= u < cdf[k+1].
inline int find_interval(const float* cdf, int n, float u) {
    int k = static_cast<int>(std::upper_bound(cdf, cdf + n + 1, u) - cdf) - 1;
    return std::clamp(k, 0, n - 1);
}

// The texel (i, j) of a w × h lat-long map, turned by `rotation` about +y,
// that `dir` looks at, and the map's v there (for the latitude's sine).
struct MapTexel {
    int i, j;
    float v;
};
MapTexel map_texel(Vec3 dir, float rotation, int w, int h) {
    float u, v;
    latlong_uv(rotate_y(dir, -rotation), u, v);
    return {std::min(w - 1, static_cast<int>(u * w)), std::min(h - 1, static_cast<int>(v * h)), v};
}
}  // namespace

Color Environment::eval(Vec3 dir) const {
    if (m_kind == EnvironmentDesc::Kind::none) return {};
    if (m_kind == EnvironmentDesc::Kind::constant) return m_constant;
    const auto [i, j, v] = map_texel(dir, m_rotation, m_w, m_h);
    return m_pixels[size_t(j) * m_w + i];
}

float Environment::pdf(Vec3 dir) const {
    if (m_kind == EnvironmentDesc::Kind::none) return 0;
    if (m_kind == EnvironmentDesc::Kind::constant) return 1.0f / (4 * PI);
    const auto [i, j, v] = map_texel(dir, m_rotation, m_w, m_h);
    float p_row = m_row_cdf[j + 1] - m_row_cdf[j];
    const float* cdf = &m_col_cdf[size_t(j) * (m_w + 1)];
    float p_col = cdf[i + 1] - cdf[i];
    float st = std::sin(v * PI);
    if (st <= 1e-6f) return 0;
    // Density over the unit square, then to solid angle: dw = 2 pi^2 sin(theta) du dv.
    return p_row * p_col * m_w * m_h / (2 * PI * PI * st);
}

Vec3 Environment::sample(float u1, float u2, float& pdf_out, Color& radiance) const {
    if (m_kind == EnvironmentDesc::Kind::none) {
        pdf_out = 0;
        radiance = {};
        return {0, 1, 0};
    }
    if (m_kind == EnvironmentDesc::Kind::constant) {
        float z = 1 - 2 * u1, r = std::sqrt(std::max(0.0f, 1 - z * z)), sp, cp;
        sincos_turns(u2, sp, cp);
        pdf_out = 1.0f / (4 * PI);
        radiance = m_constant;
        return {r * cp, z, r * sp};
    }
    int j = find_interval(m_row_cdf.data(), m_h, u1);
    float dv = (u1 - m_row_cdf[j]) / std::max(1e-12f, m_row_cdf[j + 1] - m_row_cdf[j]);
    const float* cdf = &m_col_cdf[size_t(j) * (m_w + 1)];
    int i = find_interval(cdf, m_w, u2);
    float du = (u2 - cdf[i]) / std::max(1e-12f, cdf[i + 1] - cdf[i]);
    float u = (i + std::clamp(du, 0.0f, 0.999f)) / m_w, v = (j + std::clamp(dv, 0.0f, 0.999f)) / m_h;
    Vec3 d = rotate_y(latlong_direction(u, v), m_rotation);
    float st = std::sin(v * PI);
    float p = (m_row_cdf[j + 1] - m_row_cdf[j]) * (cdf[i + 1] - cdf[i]) * m_w * m_h;
    pdf_out = st > 1e-6f ? p / (2 * PI * PI * st) : 0.0f;
    radiance = m_pixels[size_t(j) * m_w + i];
    return d;
}

}  // namespace render
