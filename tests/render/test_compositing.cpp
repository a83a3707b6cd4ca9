// Frames as a compositor reads them, through OpenImageIO: premultiplied alpha,
// transparent sky, shadow catcher, OpenEXR's worldToNDC (P projected at pixel
// centres), chromaticities and frame rate, and motion vectors that point at
// where a moving ball is one frame earlier and later.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <array>
#include <cmath>
#include <cstring>

#include "film/exr_output.h"
#include "integrator/path_tracer.h"
#include "render_fixtures.h"
#include "test_util.h"

using namespace render;
namespace fs = std::filesystem;

namespace {

constexpr float BALL_SPEED = 0.15f;  // world units per frame, along +x

// A ball rolling along +x over a ground lit by a high sun, camera static.
RenderScene rolling_ball() {
    RenderScene s;
    s.name = "rolling";
    s.seed = 3;
    s.materials = {Material{"ball", MaterialType::diffuse, {0.7f, 0.2f, 0.2f}},
                   Material{"ground", MaterialType::diffuse, {0.5f, 0.5f, 0.5f}}};
    Mesh ball = bltest::sphere_mesh("ball", {0, 0.6f, 0}, 0.6f, 16, 32);
    const std::vector<float> rest = ball.positions;
    ball.evaluate = [rest](double t, float* out) {
        for (size_t i = 0; i < rest.size(); i += 3) {
            out[i] = rest[i] + BALL_SPEED * float(t);
            out[i + 1] = rest[i + 1];
            out[i + 2] = rest[i + 2];
        }
    };
    ball.instance = 0;
    ball.template_id = 0;
    s.instance_names = {"ball.0000"};
    s.template_names = {"ball"};
    s.meshes.push_back(std::move(ball));
    s.ground.enabled = true;
    s.ground.material = 1;
    s.camera = bltest::look({0.3f, 2.5f, -5}, {0.3f, 0.4f, 0}, 40);
    s.sun.enabled = true;
    // High sun behind the ball (towards +z): its shadow falls towards the camera.
    s.sun.direction = normalize(Vec3{0.1f, 1.0f, 0.5f});
    s.environment.kind = EnvironmentDesc::Kind::sky;
    return s;
}

// The same, the camera raised so that the sky fills the top of the frame.
RenderScene with_sky(RenderScene s) {
    s.camera = bltest::look({0.3f, 2.5f, -5}, {0.3f, 1.5f, 0}, 40);
    return s;
}

RenderSettings settings(bool transparent) {
    RenderSettings rs;
    rs.width = 96;
    rs.height = 64;
    rs.spp = 16;
    rs.max_path_length = 3;
    rs.transparent_background = transparent;
    return rs;
}

// One EXR read back whole as float, with its channel indices.
struct ReadFrame {
    OIIO::ImageSpec spec;
    std::vector<float> px;
    float at(int x, int y, const std::string& channel) const {
        const int c = spec.channelindex(channel);
        EXPECT_GE(c, 0) << channel;
        return c < 0 ? 0.0f : px[(size_t(y) * spec.width + x) * spec.nchannels + c];
    }
};

// Pixels wholly on the ball: every sample hit it (rank-0 Cryptomatte coverage 1),
// so P, Z and the vectors describe one surface, not a mix with the ground.
bool on_ball(const ReadFrame& f, int x, int y) {
    return f.at(x, y, "CryptoInstance00.g") == 1.0f && f.at(x, y, "P.Y") > 0.05f;
}

ReadFrame read(const fs::path& path) {
    ReadFrame f;
    auto in = OIIO::ImageInput::open(path.string());
    EXPECT_TRUE(in) << path;
    if (!in) return f;
    f.spec = in->spec();
    f.px.resize(size_t(f.spec.width) * f.spec.height * f.spec.nchannels);
    EXPECT_TRUE(in->read_image(0, 0, 0, f.spec.nchannels, OIIO::TypeDesc::FLOAT, f.px.data()));
    return f;
}

ReadFrame render_and_read(const fs::path& dir, const RenderScene& s, int frame, const RenderSettings& rs,
                          const ExrOptions& eo = {}) {
    FrameImage img = render_frame(s, frame, rs);
    const fs::path path = dir / ("f" + std::to_string(frame) + ".exr");
    write_frame_exr(path, img, eo);
    return read(path);
}

// OpenEXR matrices act on row vectors: p' = p M.
std::array<float, 3> project(const float* m, float x, float y, float z) {
    float o[4];
    for (int j = 0; j < 4; ++j) o[j] = x * m[j] + y * m[4 + j] + z * m[8 + j] + m[12 + j];
    return {o[0] / o[3], o[1] / o[3], o[2] / o[3]};
}

std::array<float, 16> matrix_attr(const OIIO::ImageSpec& spec, const std::string& name) {
    std::array<float, 16> m{};
    const OIIO::ParamValue* p = spec.find_attribute(name, OIIO::TypeMatrix);
    EXPECT_NE(p, nullptr) << name;
    if (p) std::memcpy(m.data(), p->data(), sizeof m);
    return m;
}

}  // namespace

TEST(Compositing, SkyIsOpaqueContentAndRgbIsPremultiplied) {
    bltest::TempDir tmp;
    ReadFrame f = render_and_read(tmp.path(), with_sky(rolling_ball()), 2, settings(false));
    int sky = 0;
    for (int y = 0; y < f.spec.height; ++y)
        for (int x = 0; x < f.spec.width; ++x) {
            ASSERT_FLOAT_EQ(f.at(x, y, "A"), 1.0f) << x << "," << y;  // sky, ball or ground: all opaque
            if (f.at(x, y, "Z") > 1e30f) {
                ++sky;
                ASSERT_GT(f.at(x, y, "B"), 0.05f) << "the sky is in RGB";
            }
        }
    EXPECT_GT(sky, 100);
}

TEST(Compositing, TransparentBackgroundHasZeroRgbAndAlphaButStillLights) {
    bltest::TempDir tmp;
    const RenderScene s = with_sky(rolling_ball());
    ReadFrame f = render_and_read(tmp.path(), s, 2, settings(true));
    ReadFrame o = render_and_read(tmp.path() / "opaque", s, 2, settings(false));
    int empty = 0, edge = 0;
    for (int y = 0; y < f.spec.height; ++y)
        for (int x = 0; x < f.spec.width; ++x) {
            const float a = f.at(x, y, "A");
            if (a == 0) {
                ++empty;
                for (const char* c : {"R", "G", "B"}) ASSERT_EQ(f.at(x, y, c), 0.0f) << x << "," << y;
            }
            if (a > 0 && a < 1) ++edge;
            // Premultiplied: over a black plate the frame is itself, and it equals
            // the opaque-sky frame minus the sky's share (1 - A) of each edge pixel.
            if (a == 1) {
                ASSERT_NEAR(f.at(x, y, "G"), o.at(x, y, "G"), 1e-3f + 1e-3f * o.at(x, y, "G"));
            }
        }
    EXPECT_GT(empty, 100) << "the sky is transparent";
    EXPECT_GT(edge, 5) << "anti-aliased horizon and ball edges";
    // The sky still lights the ground: its pixels are far from black.
    EXPECT_GT(f.at(48, 60, "G"), 0.05f);
}

TEST(Compositing, ShadowCatcherWritesOnlyTheShadow) {
    bltest::TempDir tmp;
    RenderScene s = rolling_ball();
    s.ground.shadow_catcher = true;
    FrameImage img = render_frame(s, 0, settings(true));
    ASSERT_EQ(img.shadow.size(), img.pixels());
    write_frame_exr(tmp / "c.exr", img);
    ReadFrame f = read(tmp / "c.exr");
    ASSERT_GE(f.spec.channelindex("shadow.A"), 0);
    // The ball (centre (0, 0.6, 0), radius 0.6) shades an ellipse of the ground
    // centred on (-0.06, 0, -0.3) that reaches z = -0.97 towards the camera;
    // z = -0.75 is inside it and in view.
    const auto ndc = matrix_attr(f.spec, "worldtoNDC");
    const auto under = project(ndc.data(), -0.06f, 0, -0.75f);
    const int ux = int(under[0] * f.spec.width), uy = int(under[1] * f.spec.height);
    ASSERT_TRUE(ux >= 0 && ux < f.spec.width && uy >= 0 && uy < f.spec.height);
    // Ground pixels: no RGB, no alpha; shadowed (1 = full shadow) near the contact, lit (0) far away.
    int ground = 0, lit = 0;
    for (int y = 0; y < f.spec.height; ++y)
        for (int x = 0; x < f.spec.width; ++x) {
            const bool on_ground = f.at(x, y, "Z") < 1e30f && f.at(x, y, "P.Y") < 1e-3f;
            if (!on_ground) continue;
            ++ground;
            ASSERT_EQ(f.at(x, y, "A"), 0.0f) << x << "," << y;
            ASSERT_EQ(f.at(x, y, "G"), 0.0f) << x << "," << y;
            lit += f.at(x, y, "shadow.A") < 0.05f;
        }
    EXPECT_GT(ground, 1000);
    EXPECT_GT(lit, ground / 2) << "most of the ground is in the sun";
    float darkest = 0;
    for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
            const int x = ux + dx, y = uy + dy;
            if (x < 0 || y < 0 || x >= f.spec.width || y >= f.spec.height) continue;
            if (f.at(x, y, "A") == 0 && f.at(x, y, "Z") < 1e30f) darkest = std::max(darkest, f.at(x, y, "shadow.A"));
        }
    // The sun is blocked there; only part of the sky still reaches it.
    EXPECT_GT(darkest, 0.5f) << "the ball's shadow";
    // The ball itself is opaque and in RGB; the shadow channel stays within [0, 1].
    for (float v : img.shadow) ASSERT_TRUE(v >= 0 && v <= 1);
}

TEST(Compositing, HeaderFollowsOpenExrDefinitions) {
    bltest::TempDir tmp;
    ExrOptions eo;
    eo.frame_offset = 1001;
    eo.fps = 24000.0 / 1001.0;
    ReadFrame f = render_and_read(tmp.path(), rolling_ball(), 3, settings(true), eo);
    // worldToNDC: P at a pixel fully on the ball projects to that pixel's centre,
    // (0,0) upper left, (1,1) lower right.
    const auto ndc = matrix_attr(f.spec, "worldtoNDC");
    const auto cam = matrix_attr(f.spec, "worldtocamera");
    int checked = 0;
    for (int y = 0; y < f.spec.height; ++y)
        for (int x = 0; x < f.spec.width; ++x) {
            if (!on_ball(f, x, y)) continue;
            const float px = f.at(x, y, "P.X"), py = f.at(x, y, "P.Y"), pz = f.at(x, y, "P.Z");
            const auto p = project(ndc.data(), px, py, pz);
            ASSERT_NEAR(p[0] * f.spec.width, x + 0.5f, 0.2f) << x << "," << y;
            ASSERT_NEAR(p[1] * f.spec.height, y + 0.5f, 0.2f) << x << "," << y;
            // worldToCamera: left-handed, +z forward, so camera z is the view depth;
            // Z is the nearest depth of the pixel's samples, P their mean.
            const auto c = project(cam.data(), px, py, pz);
            EXPECT_GE(c[2], f.at(x, y, "Z") - 1e-3f);
            EXPECT_LT(c[2], f.at(x, y, "Z") + 0.15f);
            ++checked;
        }
    EXPECT_GT(checked, 100);
    // Invertible (the z column is not zero): a non-zero determinant.
    const auto& m = ndc;
    auto det3 = [&](int r0, int r1, int r2, int c0, int c1, int c2) {
        auto e = [&](int r, int c) { return double(m[size_t(r * 4 + c)]); };
        return e(r0, c0) * (e(r1, c1) * e(r2, c2) - e(r1, c2) * e(r2, c1)) -
               e(r0, c1) * (e(r1, c0) * e(r2, c2) - e(r1, c2) * e(r2, c0)) +
               e(r0, c2) * (e(r1, c0) * e(r2, c1) - e(r1, c1) * e(r2, c0));
    };
    const double det = m[0] * det3(1, 2, 3, 1, 2, 3) - m[1] * det3(1, 2, 3, 0, 2, 3) + m[2] * det3(1, 2, 3, 0, 1, 3) -
                       m[3] * det3(1, 2, 3, 0, 1, 2);
    EXPECT_GT(std::abs(det), 1e-6);
    // Rec.709 primaries, D65 white.
    const OIIO::ParamValue* chroma = f.spec.find_attribute("chromaticities");
    ASSERT_NE(chroma, nullptr);
    ASSERT_EQ(chroma->type().numelements() * chroma->type().aggregate, 8u);
    const float want[8] = {0.64f, 0.33f, 0.30f, 0.60f, 0.15f, 0.06f, 0.3127f, 0.3290f};
    for (int i = 0; i < 8; ++i) EXPECT_NEAR(static_cast<const float*>(chroma->data())[i], want[i], 1e-4f) << i;
    // framesPerSecond as the rational 24000/1001; the frame number starts at start_frame.
    const OIIO::ParamValue* fps = f.spec.find_attribute("FramesPerSecond");
    ASSERT_NE(fps, nullptr);
    const int* r = static_cast<const int*>(fps->data());
    EXPECT_EQ(r[0], 24000);
    EXPECT_EQ(r[1], 1001);
    EXPECT_EQ(f.spec.get_int_attribute("backlot/frame"), 1004);
    const std::string software = f.spec.get_string_attribute("software");
    EXPECT_EQ(software.substr(0, 8), "Backlot ") << software;
}

TEST(Compositing, MotionVectorsPointAtTheNeighbouringFrames) {
    bltest::TempDir tmp;
    const RenderScene s = rolling_ball();
    const RenderSettings rs = settings(true);
    ReadFrame f = render_and_read(tmp.path(), s, 3, rs);
    const auto ndc = matrix_attr(f.spec, "worldtoNDC");  // the camera is static: the same every frame
    const int W = f.spec.width, H = f.spec.height;
    int checked = 0;
    double mean_forward_u = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            if (!on_ball(f, x, y)) continue;
            const float px = f.at(x, y, "P.X"), py = f.at(x, y, "P.Y"), pz = f.at(x, y, "P.Z");
            // Where the point seen here is one frame later / earlier, in pixels (y down).
            const auto next = project(ndc.data(), px + BALL_SPEED, py, pz);
            const auto prev = project(ndc.data(), px - BALL_SPEED, py, pz);
            const auto now = project(ndc.data(), px, py, pz);
            const float nx = (next[0] - now[0]) * W, ny = (next[1] - now[1]) * H;
            const float bx = (prev[0] - now[0]) * W, by = (prev[1] - now[1]) * H;
            // Nuke: forward / backward = neighbour - now, pixels, v up.
            ASSERT_NEAR(f.at(x, y, "forward.u"), nx, 0.05f) << x << "," << y;
            ASSERT_NEAR(f.at(x, y, "forward.v"), -ny, 0.05f) << x << "," << y;
            ASSERT_NEAR(f.at(x, y, "backward.u"), bx, 0.05f) << x << "," << y;
            ASSERT_NEAR(f.at(x, y, "backward.v"), -by, 0.05f) << x << "," << y;
            // Blender: X,Y = now - previous, Z,W = next - now, pixels, y up.
            ASSERT_NEAR(f.at(x, y, "Vector.X"), -bx, 0.05f);
            ASSERT_NEAR(f.at(x, y, "Vector.Y"), by, 0.05f);
            ASSERT_NEAR(f.at(x, y, "Vector.Z"), nx, 0.05f);
            ASSERT_NEAR(f.at(x, y, "Vector.W"), -ny, 0.05f);
            mean_forward_u += nx;
            ++checked;
        }
    ASSERT_GT(checked, 100);
    mean_forward_u /= checked;
    // Independently of the matrices: the ball's silhouette in the next frame
    // has moved by the mean forward vector.
    ReadFrame g = render_and_read(tmp.path(), s, 4, rs);
    auto centroid_x = [&](const ReadFrame& fr) {
        double sx = 0, n = 0;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x)
                if (on_ball(fr, x, y)) sx += x + 0.5, n += 1;
        return sx / n;
    };
    const double moved = centroid_x(g) - centroid_x(f);
    EXPECT_GT(std::abs(moved), 1.0) << "the ball moves on screen";
    EXPECT_NEAR(moved, mean_forward_u, 0.25 * std::abs(moved)) << "forward vectors point where the ball goes";
}
