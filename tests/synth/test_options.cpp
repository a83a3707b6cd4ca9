// The one description of the scene file's option keys (scene/options.h): the
// parser reads every key by it, every [synthesis] key reaches the encoded
// options (or the analysis), and the reference tables are generated from it.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "pipeline/pipeline.h"
#include "scene/options.h"
#include "scene/scene_parser.h"
#include "segment/segmentation.h"
#include "synthesis/plan.h"
#include "test_util.h"

using namespace synth;
namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// A value inside the key's range that differs from its default.
template <typename Desc>
double other_value(const OptionSpec<Desc>& spec, double def) {
    double lo = std::isfinite(spec.range.lo) ? spec.range.lo : -1.0;
    double hi = std::isfinite(spec.range.hi) ? spec.range.hi : lo + 10.0;
    double v = def + 1.0 <= hi ? def + 1.0 : (lo + def) / 2.0;
    if (v == def || (spec.range.lo_open && v <= lo)) v = (lo + hi) / 2.0;
    return v;
}

template <typename Desc>
bool is_integer(const OptionSpec<Desc>& spec) {
    return option_type(spec) == "integer";
}

// Parses "[section]\nkey = value" and returns the parsed struct's value.
template <typename Desc>
void expect_every_key_parsed(const char* section, const std::vector<OptionSpec<Desc>>& specs,
                             const Desc& (*pick)(const SceneDesc&)) {
    static const Desc defaults{};  // static: gcc 12 sees a value-initialised local as maybe uninitialised
    for (const auto& spec : specs) {
        if (std::holds_alternative<std::monostate>(spec.field)) continue;
        double def = option_value(spec, defaults);
        std::string text;
        double want = 0;
        if (!spec.choices.empty()) {
            want = def == 0 ? 1 : 0;
            text = str_cat("\"", spec.choices.at(size_t(want)), "\"");
        } else if (option_type(spec) == "boolean") {
            want = def == 0 ? 1 : 0;
            text = want ? "true" : "false";
        } else {
            want = other_value(spec, std::isnan(def) ? spec.range.hi : def);  // an empty optional: any value
            if (is_integer(spec)) want = std::floor(want);
            std::ostringstream s;
            s.precision(17);
            s << want;
            text = s.str();
            if (!is_integer(spec) && text.find('.') == std::string::npos && text.find('e') == std::string::npos)
                text += ".0";
        }
        SceneParseResult r =
            parse_scene_string(str_cat("version = 1\n[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\n[",
                                       section, "]\n", spec.key, " = ", text, "\n"),
                               "snippet.toml", "/scenes");
        ASSERT_TRUE(r.ok()) << section << "." << spec.key << " = " << text;
        EXPECT_EQ(option_value(spec, pick(r.scene)), want) << section << "." << spec.key;
        EXPECT_NE(want, def) << section << "." << spec.key;
    }
}

}  // namespace

TEST(SceneOptions, ParserReadsEveryDescribedKey) {
    expect_every_key_parsed<SynthesisDesc>("synthesis", synthesis_option_specs(),
                                           [](const SceneDesc& s) -> const SynthesisDesc& { return s.synthesis; });
    expect_every_key_parsed<RenderDesc>("render", render_option_specs(),
                                        [](const SceneDesc& s) -> const RenderDesc& { return s.render; });
    expect_every_key_parsed<AnalysisDesc>(
        "template.analysis", analysis_option_specs(),
        [](const SceneDesc& s) -> const AnalysisDesc& { return s.templates.at(0).analysis; });
}

TEST(SceneOptions, AnalysisKeysReachTheSegmentation) {
    // The printed default of `alpha` is the segmentation's own, and a written
    // key is what the analysis is run with (pipeline.cpp hands them over).
    const auto& specs = analysis_option_specs();
    auto alpha = std::find_if(specs.begin(), specs.end(), [](const auto& s) { return std::string(s.key) == "alpha"; });
    ASSERT_NE(alpha, specs.end());
    EXPECT_EQ(option_default(*alpha).rfind(str_cat(SegmentOptions{}.alpha), 0), 0u) << option_default(*alpha);
    SceneParseResult r = parse_scene_string(
        "version = 1\n[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\n"
        "analysis = { groups = 3, rule = \"alpha\", alpha = 0.8 }\n",
        "snippet.toml", "/scenes");
    ASSERT_TRUE(r.ok());
    const AnalysisDesc& a = r.scene.templates.at(0).analysis;
    EXPECT_EQ(a.groups, 3);
    EXPECT_EQ(a.rule, 1);
    EXPECT_EQ(a.alpha, 0.8);
    SceneParseResult bad = parse_scene_string(
        "version = 1\n[[template]]\nname = \"flag\"\nsource = \"sample:flag\"\nanalysis = { rule = \"alfa\" }\n",
        "snippet.toml", "/scenes");
    EXPECT_FALSE(bad.ok());
}

TEST(SceneOptions, EverySynthesisKeyReachesTheEncodedOptionsOrTheAnalysis) {
    SynthesisOptions base;
    apply_synthesis_keys(SynthesisDesc{}, base);
    for (const auto& spec : synthesis_option_specs()) {
        ASSERT_FALSE(std::holds_alternative<std::monostate>(spec.field)) << spec.key;
        SynthesisDesc d;
        std::visit(
            [&](auto field) {
                using F = decltype(field);
                if constexpr (std::is_same_v<F, std::optional<double> SynthesisDesc::*>) {
                    d.*field = other_value(spec, spec.range.hi);
                } else if constexpr (!std::is_same_v<F, std::monostate>) {
                    using T = std::decay_t<decltype(d.*field)>;
                    d.*field = T(other_value(spec, double(d.*field)));
                }
            },
            spec.field);
        SynthesisOptions o;
        apply_synthesis_keys(d, o);
        if (is_analysis_key(spec.key))
            EXPECT_EQ(encode_options(o), encode_options(base)) << spec.key << " sets the analysis, not the walk";
        else
            EXPECT_NE(encode_options(o), encode_options(base)) << spec.key << " never reaches the plan's options";
    }
}

TEST(SceneOptions, EncodedOptionsRoundTripEveryField) {
    // Each field of for_each_option changed on its own survives the plan's encoding.
    SynthesisOptions base;
    int fields = 0;
    for_each_option(base, [&](const char* name, const char*, auto&) {
        SynthesisOptions o;
        int k = 0;
        for_each_option(o, [&](const char*, const char*, auto& v) {
            using T = std::decay_t<decltype(v)>;
            if (k++ != fields) return;
            if constexpr (std::is_same_v<T, bool>)
                v = !v;
            else if constexpr (std::is_same_v<T, SynthesisOptions::Method>)
                v = SynthesisOptions::Method::naive;
            else
                v = v + T(3);
        });
        ++fields;
        Plan p;
        p.options = o;
        EXPECT_NE(encode_options(o), encode_options(base)) << name;
        EXPECT_EQ(decode_plan(encode_plan(p)).options, o) << name;
    });
    EXPECT_EQ(fields, 18);  // a new SynthesisOptions field is listed in for_each_option
}

TEST(SceneOptions, ReferenceTablesAreTheGeneratedOnes) {
    const fs::path root = bltest::test_data().parent_path().parent_path();
    for (const char* doc : {"synth/scene/SCENE_FILE.md", "README.md"}) {
        const std::string text = read_text(root / doc);
        ASSERT_FALSE(text.empty()) << doc;
        for (const char* section : {"synthesis", "render", "analysis"})
            EXPECT_NE(text.find(options_markdown(section)), std::string::npos)
                << doc << ": the [" << section << "] table differs from `backlot-synth options --markdown " << section
                << "`; paste its output";
    }
}
