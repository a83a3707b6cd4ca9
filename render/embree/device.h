// RAII Embree device whose error callback records and logs but never throws;
// check() turns a recorded error into synth::Error after a commit.
#pragma once

#include <mutex>
#include <string>

struct RTCDeviceTy;

namespace render {

class Device {
public:
    /// @param[in] config  Embree device configuration string ("" = defaults)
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
