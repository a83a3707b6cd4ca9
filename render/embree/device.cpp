#include "embree/device.h"

#include <embree3/rtcore.h>

#include "base/error.h"
#include "base/log.h"

namespace render {
namespace {

const char* error_name(RTCError code) {
    switch (code) {
        case RTC_ERROR_NONE: return "none";
        case RTC_ERROR_UNKNOWN: return "unknown";
        case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
        case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
        case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
        case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
        case RTC_ERROR_CANCELLED: return "cancelled";
    }
    return "?";
}

void error_callback(void* user, RTCError code, const char* str) {
    // Never throw through Embree: record and log only.
    static_cast<Device*>(user)->record_error(static_cast<int>(code), str);
}

}  // namespace

Device::Device(const std::string& config) {
    m_device = rtcNewDevice(config.empty() ? nullptr : config.c_str());
    if (!m_device)
        synth::fail(synth::Exit::internal, synth::FileLoc{}, "cannot create the Embree device: ",
                    error_name(rtcGetDeviceError(nullptr)));
    rtcSetDeviceErrorFunction(m_device, error_callback, this);
}

Device::~Device() {
    if (m_device) rtcReleaseDevice(m_device);
}

void Device::record_error(int code, const char* message) {
    std::string text = std::string("Embree error (") + error_name(static_cast<RTCError>(code)) +
                       "): " + (message ? message : "");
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
        message = m_last_error.empty() ? std::string("Embree error (") + error_name(code) + ")"
                                       : m_last_error;
    }
    synth::fail(synth::Exit::internal, synth::FileLoc{}, what, ": ", message);
}

}  // namespace render
