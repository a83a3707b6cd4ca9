#include "scene/options.h"

#include <cmath>
#include <sstream>

#include "base/error.h"

namespace synth {
namespace {

constexpr OptionRange between(double lo, double hi) { return {lo, hi, false, false}; }
constexpr OptionRange open_closed(double lo, double hi) { return {lo, hi, true, false}; }
constexpr OptionRange none() { return {}; }

using S = SynthesisDesc;
using R = RenderDesc;
using A = AnalysisDesc;

// Numbers as the reference tables write them: 100 000, 10⁶, −30, 0.15.
std::string doc_number(double v) {
    if (v < 0) return "−" + doc_number(-v);
    if (v >= 1e6 && v == std::floor(v)) {
        double e = std::log10(v);
        if (e == std::floor(e)) {
            static const char* SUP[] = {"⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
            std::string s = "10";
            for (char c : std::to_string(int(e))) s += SUP[c - '0'];
            return s;
        }
    }
    if (v == std::floor(v) && v < 1e15) {
        std::string d = std::to_string(int64_t(v));
        if (d.size() <= 4) return d;
        std::string out;
        for (size_t i = 0; i < d.size(); ++i) {
            if (i > 0 && (d.size() - i) % 3 == 0) out += ' ';
            out += d[i];
        }
        return out;
    }
    std::ostringstream s;
    s.precision(10);
    s << v;
    return s.str();
}

template <typename Desc>
std::string markdown_rows(const std::vector<OptionSpec<Desc>>& specs) {
    std::string out = "| key | type | default | range | meaning |\n|---|---|---|---|---|\n";
    for (const auto& s : specs)
        out += str_cat("| `", s.key, "` | ", option_type(s), " | ", option_default(s), " | ", option_range(s), " | ",
                       s.doc, " |\n");
    return out;
}

template <typename Desc>
std::string text_rows(const char* header, const std::vector<OptionSpec<Desc>>& specs) {
    std::string out = str_cat(header, "\n");
    for (const auto& s : specs) {
        std::string head = str_cat("  ", s.key, " (", option_type(s), ", default ", option_default(s));
        std::string range = option_range(s);
        out += str_cat(head, range.empty() ? "" : str_cat(", ", range), ")\n      ", s.doc, "\n");
    }
    return out;
}

// A choice as the reference tables write it: `"alpha"`.
std::string quoted(const std::string& choice) { return str_cat("`\"", choice, "\"`"); }

}  // namespace

// [synthesis]: the walk's objective and search (synthesis/synthesis.h), plus the
// two analysis keys (window, blend_frames) a scene sets for its motion graphs.
const std::vector<OptionSpec<SynthesisDesc>>& synthesis_option_specs() {
    static const std::vector<OptionSpec<S>> specs = {
        {"alpha", &S::alpha, between(0, 1e6), "weight α of the constraint cost in E = ΣD + α Σ\\|c − ĉ\\| + βT"},
        {"beta", &S::beta, between(0, 1e6), "cost β per transition"},
        {"iterations", &S::iterations, between(0, 100000),
         "subsequence-replacement windows tried per group per 1,000 output frames where the exact search over the "
         "whole output does not run (incremental edits; outputs past 2^24 output × source frames)"},
        {"window", &S::cost_window, between(1, 64),
         "window k of the transition cost D (frames); transitions with \\|p − q\\| ≤ k are dropped (not the "
         "replacement span L, which synthesis sets itself)"},
        {"blend_frames", &S::blend_frames, between(0, 1000),
         "B_max of Eq. 1 (frames; 0 = 0.1 F as in the paper). Eq. 1 gives each transition's blend length; synthesis "
         "lengthens it (up to 24 frames, half the clip) until the blended jump keeps the acceleration within 1.8 × "
         "the group's natural level, and drops transitions that no such blend smooths"},
        {"initial_section", &S::initial_section, open_closed(0, 1),
         "fraction of the source's frames scanned for the initial piece"},
        {"overlap_run", &S::overlap_run, between(1, 1e9),
         "consecutive frames shown in step with the nearest same-template neighbour (inside pieces of at least "
         "`overlap_piece` frames) that trigger a re-synthesis of the instance: up to 3 per instance, each starting "
         "where the neighbour does not and costing 4 × more per frame shared with it than the one before"},
        {"overlap_piece", &S::overlap_piece, between(1, 1e9),
         "only pieces at least this long — runs of consecutive source frames without a transition (a looping clip's "
         "wrap continues a piece), per vertex group — are compared with the neighbour; 1 compares every frame, so "
         "that no neighbour plays in step for `overlap_run` frames however short its pieces; 100 is the paper's "
         "rule (§6), under which walks that jump every few frames may stay in step with a neighbour throughout"},
        {"min_piece", &S::min_piece, between(1, 10000),
         "frames a piece plays before the walk may jump again (raised per layer to hold 90 % of its transitions' "
         "blends, lowered where its graph cannot be walked with pieces that long); keeps a group from dithering "
         "between the few frames that match the force best"},
        {"seam_band", &S::seam_band, between(0, 1),
         "width of the band where neighbouring groups' motions are blended across a seam, as a fraction of the "
         "template's bounding-box diagonal (0 = no blending)"},
        {"beam", &S::beam, between(1, 1024),
         "walk states kept per output frame by each replacement window (incremental edits) and, past the exact "
         "search's memory bound (2^24 output × source frames), by the search over the whole output at 4 × this; "
         "more finds lower E at proportionally more time (`compare` reports the optimality gap to the exact "
         "optimum)"},
    };
    return specs;
}

// [render]: what backlot-render traces and writes (render_inputs.h checks the paths).
const std::vector<OptionSpec<RenderDesc>>& render_option_specs() {
    static const std::vector<OptionSpec<R>> specs = {
        {"width", &R::width, between(1, 32768), "image width in pixels"},
        {"height", &R::height, between(1, 32768), "image height in pixels"},
        {"spp", &R::spp, between(1, 1000000), "samples per pixel"},
        {"max_depth", &R::max_depth, between(1, 1000), "path length (bounces)"},
        {"geometry_cache_mb", &R::geometry_cache_mb, between(0, 1 << 24),
         "MB the renderer keeps of shared instance geometry (least recently used evicted first); 0 = a quarter of "
         "the machine's memory"},
        {"lod", &R::lod, none(),
         "levels of detail for shared instances: each instance, per frame, at the coarsest level of its template "
         "whose geometric error projects to <= 0.5 px (`--lod` / `--no-lod` override); render only, so the plan "
         "stays valid"},
        {"sun",
         {},
         none(),
         "`direction` `[x, y, z]` towards the sun, non-zero (default `[0.3, 1, -0.5]`, normalised); "
         "`angular_diameter_deg` (0, 90] (0.53); `intensity` [0, 10⁶] (3)",
         "table",
         "see meaning",
         ""},
        {"environment", {}, none(), "lat-long HDR/EXR, relative to the scene file", "string", "none", ""},
        {"environment_intensity", &R::environment_intensity, between(0, MAX_INTENSITY),
         "multiplier of the environment"},
        {"exposure", &R::exposure, between(-30, 30), "EV stops"},
        {"shutter", &R::shutter, between(0, 1), "motion-blur shutter as a fraction of a frame (0 = off)"},
        {"dwaa", &R::dwaa, none(), "DWAA-compress the beauty R, G, B (data channels stay lossless)"},
        {"dwaa_level", &R::dwaa_level, open_closed(0, 1000), "DWA compression level"},
        {"max_memory_gb", &R::max_memory_gb, between(0, 1e6),
         "budget: refuse scenes whose estimated peak memory is above it (0 = this machine's physical memory); see "
         "\"Limits and budgets\""},
        {"max_rays", &R::max_rays, open_closed(0, 1e21), "budget: refuse scenes whose ray count is above it"},
        {"background",
         {},
         none(),
         "`\"sky\"`: the sky is opaque content (A = 1, its radiance in RGB); `\"transparent\"`: A = 0 and RGB = 0 "
         "where camera rays escape — the sky still lights the scene",
         "string",
         "`\"sky\"`",
         "`\"sky\"` \\| `\"transparent\"`"},
        {"ground",
         {},
         none(),
         "`\"shadow_catcher\"`: the ground is left out of RGB and A and its shadowing is written as the `shadow` "
         "layer (1 = full shadow, 0 = lit); it still bounces light; `\"hidden\"`: no ground at all",
         "string",
         "`\"visible\"`",
         "`\"visible\"` \\| `\"shadow_catcher\"` \\| `\"hidden\"`"},
    };
    return specs;
}

// A [[template]]'s `analysis` table: how its motion is cut into vertex groups
// (segment/segmentation.h SegmentOptions; pipeline.cpp hands them over).
const std::vector<OptionSpec<AnalysisDesc>>& analysis_option_specs() {
    static const std::vector<OptionSpec<A>> specs = {
        {"groups", &A::groups, between(0, 256),
         "number of vertex groups S; 0 = automatic; a count that cannot be met with every group at or above the "
         "floor, 3 % of the vertices and at least 8, fails with an error saying how many can"},
        {"rule",
         &A::rule,
         none(),
         "how an automatic S is chosen: `\"transitions\"`, the largest S whose extra groups buy layer transitions at "
         "bounded cost; `\"alpha\"`, the paper's αD rule",
         nullptr,
         nullptr,
         nullptr,
         {"transitions", "alpha"}},
        {"alpha", &A::alpha, open_closed(0, 1), "grouping threshold α of the `alpha` rule", nullptr,
         "0.6 (the analysis default)"},
    };
    return specs;
}

template <typename Desc>
std::string option_type(const OptionSpec<Desc>& spec) {
    if (spec.type_text) return spec.type_text;
    if (!spec.choices.empty()) return "string";
    return std::visit(
        [](auto field) -> std::string {
            using F = decltype(field);
            if constexpr (std::is_same_v<F, double Desc::*> || std::is_same_v<F, std::optional<double> Desc::*>)
                return "number";
            else if constexpr (std::is_same_v<F, bool Desc::*>)
                return "boolean";
            else if constexpr (std::is_same_v<F, std::monostate>)
                return "";
            else
                return "integer";
        },
        spec.field);
}

template <typename Desc>
std::string option_default(const OptionSpec<Desc>& spec) {
    if (spec.default_text) return spec.default_text;
    static const Desc defaults{};
    if (!spec.choices.empty()) return quoted(spec.choices.at(size_t(option_value(spec, defaults))));
    return std::visit(
        [](auto field) -> std::string {
            using F = decltype(field);
            if constexpr (std::is_same_v<F, std::monostate> || std::is_same_v<F, std::optional<double> Desc::*>)
                return "";
            else if constexpr (std::is_same_v<F, bool Desc::*>)
                return defaults.*field ? "true" : "false";
            else
                return doc_number(double(defaults.*field));
        },
        spec.field);
}

template <typename Desc>
std::string option_range(const OptionSpec<Desc>& spec) {
    if (spec.range_text) return spec.range_text;
    if (!spec.choices.empty()) {
        std::string out;
        for (const std::string& c : spec.choices) out += str_cat(out.empty() ? "" : " \\| ", quoted(c));
        return out;
    }
    const OptionRange& r = spec.range;
    bool lo = std::isfinite(r.lo), hi = std::isfinite(r.hi);
    if (lo && hi)
        return str_cat(r.lo_open ? "(" : "[", doc_number(r.lo), ", ", doc_number(r.hi), r.hi_open ? ")" : "]");
    if (lo) return str_cat(r.lo_open ? "> " : "≥ ", doc_number(r.lo));
    if (hi) return str_cat(r.hi_open ? "< " : "≤ ", doc_number(r.hi));
    return "";
}

template std::string option_type(const OptionSpec<SynthesisDesc>&);
template std::string option_type(const OptionSpec<RenderDesc>&);
template std::string option_default(const OptionSpec<SynthesisDesc>&);
template std::string option_default(const OptionSpec<RenderDesc>&);
template std::string option_range(const OptionSpec<SynthesisDesc>&);
template std::string option_range(const OptionSpec<RenderDesc>&);
template std::string option_type(const OptionSpec<AnalysisDesc>&);
template std::string option_default(const OptionSpec<AnalysisDesc>&);
template std::string option_range(const OptionSpec<AnalysisDesc>&);

std::string options_markdown(const std::string& section) {
    if (section == "synthesis") return markdown_rows(synthesis_option_specs());
    if (section == "render") return markdown_rows(render_option_specs());
    if (section == "analysis") return markdown_rows(analysis_option_specs());
    fail(Exit::usage, FileLoc{}, "options: no generated table for [", section, "] (synthesis, render, analysis)");
}

std::string options_text() {
    return text_rows("[synthesis]", synthesis_option_specs()) + "\n" + text_rows("[render]", render_option_specs()) +
           "\n" + text_rows("[[template]] analysis = { ... }", analysis_option_specs());
}

}  // namespace synth
