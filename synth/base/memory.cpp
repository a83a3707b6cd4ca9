#include "base/memory.h"

#include <sys/mman.h>

#include <cstdint>

namespace synth {

void resize_large(std::vector<float>& v, size_t n) {
    constexpr size_t HUGE_PAGE = size_t(2) << 20;
    if (n * sizeof(float) >= 4 * HUGE_PAGE && v.capacity() < n) {
        std::vector<float>().swap(v);
        v.reserve(n);
        // Advise only the whole huge pages inside the fresh, untouched block.
        uintptr_t begin = (reinterpret_cast<uintptr_t>(v.data()) + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1);
        uintptr_t end = (reinterpret_cast<uintptr_t>(v.data() + n)) & ~(HUGE_PAGE - 1);
        if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
    }
    v.resize(n);
}

}  // namespace synth
