// libFuzzer driver of one target (FUZZ_TARGET names it); an input that makes
// the reader exit 70 aborts, so libFuzzer saves it like a crash.
#include <cstdio>
#include <cstdlib>

#include "targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::string what;
    if (fuzz::run_target(FUZZ_TARGET, data, size, &what) == fuzz::Outcome::bug) {
        std::fprintf(stderr, "fuzz target %s: exit-70 outcome: %s\n", FUZZ_TARGET, what.c_str());
        std::abort();
    }
    return 0;
}
