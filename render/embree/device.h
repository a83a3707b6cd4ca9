// RAII Embree device whose error callback records and logs but never throws;
// check() turns a recorded error into synth::Error after a commit.
#pragma once

#include <mutex>
#include <string>

struct RTCDeviceTy;

namespace render {

/// Environment variables that shape every Embree device (the ISA test matrix,
/// debugging on a CPU other than the farm's): BACKLOT_EMBREE_ISA forces one
/// ISA (Embree's "isa=" key), BACKLOT_EMBREE_CONFIG is appended verbatim
/// (e.g. "verbose=1,threads=2"; Embree ignores keys it does not know).
constexpr const char* ISA_ENV = "BACKLOT_EMBREE_ISA";
constexpr const char* CONFIG_ENV = "BACKLOT_EMBREE_CONFIG";
/// The values BACKLOT_EMBREE_ISA accepts (Embree 3 names).
constexpr const char* EMBREE_ISAS[] = {"sse2", "sse4.2", "avx", "avx2", "avx512"};

/// `base` followed by what the two variables add. Throws synth::Error
/// (Exit::usage) naming the variable for an unknown ISA.
std::string embree_config(const std::string& base = "");

class Device {
public:
    /// @param[in] config  Embree device configuration string ("" = defaults),
    ///                    extended by embree_config(). An ISA the CPU lacks is Exit::usage.
    explicit Device(const std::string& config = "");
    ~Device();
    Device(const Device&) = delete;
    Device& operator=(const Device&) = delete;

    RTCDeviceTy* handle() const { return m_device; }
    /// Throws synth::Error (Exit::internal) naming `what` if Embree reported an
    /// error since the last check (callback record or rtcGetDeviceError).
    void check(const char* what);
    /// Number of errors reported so far.
    int error_count() const;

    /// Used by the callback; public so the C callback can reach it.
    void record_error(int code, const char* message);

private:
    RTCDeviceTy* m_device = nullptr;
    mutable std::mutex m_mutex;
    std::string m_last_error;
    int m_errors = 0;
    int m_checked = 0;
};

}  // namespace render
