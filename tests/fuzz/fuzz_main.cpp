// libFuzzer driver of one target (FUZZ_TARGET names its function); an input
// that makes the reader exit 70 aborts, so libFuzzer saves it like a crash.
#include <cstdio>
#include <cstdlib>

#include "targets.h"

#define BL_STR2(x) #x
#define BL_STR(x) BL_STR2(x)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::string what;
    if (fuzz::classify(fuzz::FUZZ_TARGET, data, size, &what) == fuzz::Outcome::bug) {
        std::fprintf(stderr, "fuzz target %s: exit-70 outcome: %s\n", BL_STR(FUZZ_TARGET), what.c_str());
        std::abort();
    }
    return 0;
}
