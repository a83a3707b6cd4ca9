// fuzz_replay TARGET FILE|DIR...: run a fuzz target on saved inputs (the
// regression corpus) in the normal build. Exit 0 when every input ends in
// acceptance or a clean contract error, 1 when one ends as an internal error.
// A crash kills the process, which the test reports as a failure too.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "targets.h"

namespace {

struct Target {
    const char* name;
    fuzz::TargetFn fn;
};
const Target TARGETS[] = {
    {"obj", fuzz::obj},
    {"pc2", fuzz::pc2},
    {"mdd", fuzz::mdd},
    {"obj_sequence", fuzz::obj_sequence},
    {"gltf", fuzz::gltf},
    {"metadata", fuzz::metadata},
    {"scene", fuzz::scene},
    {"plan", fuzz::plan},
    {"analysis_cache", fuzz::analysis_cache},
    {"texture", fuzz::texture},
};

}  // namespace

int main(int argc, char** argv) {
    namespace fs = std::filesystem;
    if (argc < 3) {
        std::fprintf(stderr, "usage: fuzz_replay TARGET FILE|DIR...\ntargets:");
        for (const auto& t : TARGETS) std::fprintf(stderr, " %s", t.name);
        std::fprintf(stderr, "\n");
        return 64;
    }
    const std::string target = argv[1];
    fuzz::TargetFn fn = nullptr;
    for (const auto& t : TARGETS)
        if (target == t.name) fn = t.fn;
    if (!fn) {
        std::fprintf(stderr, "fuzz_replay: unknown target %s\n", target.c_str());
        return 64;
    }
    std::vector<fs::path> files;
    for (int i = 2; i < argc; ++i) {
        fs::path p(argv[i]);
        if (fs::is_directory(p)) {
            for (const auto& e : fs::directory_iterator(p))
                if (e.is_regular_file()) files.push_back(e.path());
        } else if (fs::exists(p)) {
            files.push_back(p);
        } else {
            std::fprintf(stderr, "fuzz_replay: %s: no such file or folder\n", p.c_str());
            return 66;
        }
    }
    std::sort(files.begin(), files.end());
    int bugs = 0;
    for (const auto& f : files) {
        std::ifstream in(f, std::ios::binary);
        std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        std::string what;
        fuzz::Outcome o = fuzz::classify(fn, bytes.data(), bytes.size(), &what);
        const char* label = o == fuzz::Outcome::accepted   ? "accepted"
                            : o == fuzz::Outcome::rejected ? "rejected"
                                                           : "BUG";
        std::printf("%s %s: %s%s%s\n", target.c_str(), f.filename().c_str(), label, what.empty() ? "" : ": ",
                    what.substr(0, 300).c_str());
        if (o == fuzz::Outcome::bug) ++bugs;
    }
    std::printf("%zu inputs, %d internal errors\n", files.size(), bugs);
    return bugs ? 1 : 0;
}
