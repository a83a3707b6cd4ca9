#include "embree/device.h"

#include <embree3/rtcore.h>

#include <cstdlib>

#include "base/error.h"
#include "base/log.h"

namespace render {
namespace {

const char* error_name(RTCError code) {
    switch (code) {
        case RTC_ERROR_NONE:
            return "none";
        case RTC_ERROR_UNKNOWN:
            return "unknown";
        case RTC_ERROR_INVALID_ARGUMENT:
            return "invalid argument";
        case RTC_ERROR_INVALID_OPERATION:
            return "invalid operation";
        case RTC_ERROR_OUT_OF_MEMORY:
            return "out of memory";
        case RTC_ERROR_UNSUPPORTED_CPU:
            return "unsupported CPU";
        case RTC_ERROR_CANCELLED:
            return "cancelled";
    }
    return "?";
}

void error_callback(void* user, RTCError code, const char* str) {
    // Never throw through Embree: record and log only.
    static_cast<Device*>(user)->record_error(static_cast<int>(code), str);
}

const char* env_or_empty(const char* name) {
    const char* v = std::getenv(name);
    return v ? v : "";
}

}  // namespace

std::string embree_config(const std::string& base) {
    std::string config = base;
    auto append = [&](const std::string& item) {
        if (item.empty()) return;
        if (!config.empty()) config += ",";
        config += item;
    };
    const std::string isa = env_or_empty(ISA_ENV);
    if (!isa.empty()) {
        bool known = false;
        for (const char* name : EMBREE_ISAS) known = known || isa == name;
        if (!known)
            synth::fail(synth::Exit::usage, synth::FileLoc{ISA_ENV}, "'", isa,
                        "' is not an Embree ISA (sse2, sse4.2, avx, avx2 or avx512)");
        append("isa=" + isa);
    }
    append(env_or_empty(CONFIG_ENV));
    return config;
}

Device::Device(const std::string& config) {
    const std::string full = embree_config(config);
    m_device = rtcNewDevice(full.empty() ? nullptr : full.c_str());
    if (!m_device) {
        const RTCError code = rtcGetDeviceError(nullptr);
        // A forced ISA this CPU lacks, or a bad config string, is the user's setting, not a bug.
        if (full != config)
            synth::fail(synth::Exit::usage, synth::FileLoc{}, "Embree refuses the device configuration '", full, "' (",
                        error_name(code), "; set by ", ISA_ENV, " / ", CONFIG_ENV, ")");
        synth::fail(synth::Exit::internal, synth::FileLoc{}, "cannot create the Embree device: ", error_name(code));
    }
    rtcSetDeviceErrorFunction(m_device, error_callback, this);
}

Device::~Device() {
    if (m_device) rtcReleaseDevice(m_device);
}

void Device::record_error(int code, const char* message) {
    std::string text =
        std::string("Embree error (") + error_name(static_cast<RTCError>(code)) + "): " + (message ? message : "");
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_last_error = text;
        ++m_errors;
    }
    synth::warn(text);
}

int Device::error_count() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_errors;
}

void Device::check(const char* what) {
    RTCError code = rtcGetDeviceError(m_device);
    std::string message;
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        if (m_errors == m_checked && code == RTC_ERROR_NONE) return;
        m_checked = m_errors;
        message = m_last_error.empty() ? std::string("Embree error (") + error_name(code) + ")" : m_last_error;
    }
    synth::fail(synth::Exit::internal, synth::FileLoc{}, what, ": ", message);
}

}  // namespace render
