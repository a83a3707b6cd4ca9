// Pipeline role: used by render stage 3: the sun and sky that the integrator samples for
// next-event estimation and shows where rays escape.
// Distant lights: a sun disk and an environment (constant, Preetham sky matching
// the sun, or an HDR lat-long map), each with sampling and solid-angle pdfs for
// next-event estimation with multiple importance sampling.
#pragma once

#include <string>
#include <vector>

#include "util/vec.h"

namespace render {

struct SunDesc {
    bool enabled = false;
    Vec3 direction{0, 1, 0};  ///< towards the sun (normalized on use)
    float angular_diameter_deg = 0.53f;
    Color irradiance{3, 3, 3};  ///< perpendicular irradiance of the whole disk
};

struct EnvironmentDesc {
    enum class Kind { none, constant, sky, map };
    Kind kind = Kind::constant;
    Color constant{0, 0, 0};  ///< radiance for Kind::constant
    float turbidity = 3;      ///< Preetham sky, 2..10
    float sky_scale = 0.05f;  ///< multiplies the sky's kcd/m^2 luminance
    std::string map_path;     ///< lat-long EXR for Kind::map
    float map_scale = 1;
    float map_rotation_deg = 0;        ///< about +y
    int max_map_pixels = 8192 * 4096;  ///< larger maps are refused
};

/// Lat-long layout used by sky and map: u = 0.5 + atan2(x, -z) / 2pi, v = acos(y) / pi.
Vec3 latlong_direction(float u, float v);
void latlong_uv(Vec3 dir, float& u, float& v);

class Sun {
public:
    Sun() = default;
    explicit Sun(const SunDesc& desc);
    bool enabled() const { return m_enabled; }
    Vec3 direction() const { return m_frame.n; }
    Color radiance() const { return m_radiance; }
    Color irradiance() const { return m_irradiance; }
    /// Uniform direction in the disk's cone; pdf in solid angle.
    Vec3 sample(float u1, float u2, float& pdf) const;
    float pdf(Vec3 dir) const { return dot(dir, m_frame.n) >= m_cos_max ? m_pdf : 0.0f; }
    Color eval(Vec3 dir) const { return dot(dir, m_frame.n) >= m_cos_max ? m_radiance : Color{}; }

private:
    bool m_enabled = false;
    Frame m_frame = Frame::from_normal({0, 1, 0});
    float m_cos_max = 1, m_pdf = 0;
    Color m_radiance, m_irradiance;
};

class Environment {
public:
    /// Builds tables (sky from the sun's direction; map read with OpenEXR).
    /// Throws synth::Error (no_input / data) for a missing or unusable map.
    static Environment build(const EnvironmentDesc& desc, const SunDesc& sun);

    bool black() const { return m_kind == EnvironmentDesc::Kind::none; }
    Color eval(Vec3 dir) const;
    float pdf(Vec3 dir) const;
    /// Importance-sampled direction; returns radiance, pdf in solid angle.
    Vec3 sample(float u1, float u2, float& pdf, Color& radiance) const;
    /// Mean radiance over the sphere (for picking lights).
    float mean_luminance() const { return m_mean; }

private:
    EnvironmentDesc::Kind m_kind = EnvironmentDesc::Kind::none;
    Color m_constant;
    int m_w = 0, m_h = 0;
    std::vector<Color> m_pixels;   ///< m_h rows by m_w
    std::vector<float> m_row_cdf;  ///< m_h + 1
    std::vector<float> m_col_cdf;  ///< m_h by (m_w + 1)
    float m_rotation = 0;          ///< radians about +y
    float m_mean = 0;
    void build_tables();
};

/// Preetham et al. 1999 sky radiance (linear sRGB, before scale) for a view
/// direction and a sun direction (both normalized, y up).
Color preetham_sky(Vec3 dir, Vec3 sun_dir, float turbidity);

}  // namespace render
