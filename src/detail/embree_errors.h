#pragma once
// Embree's errors, per device (private to furrow's libraries): the device's error callback records
// the first error and its message, and check() turns it, or rtcGetDeviceError's code, into an
// IoError naming what was being built. Without a callback Embree prints its errors on stderr.
#include <furrow/core/error.h>

#include <embree3/rtcore.h>

#include <mutex>
#include <string>

namespace furrow::detail {

struct EmbreeErrors {
  std::mutex mutex;
  RTCError code = RTC_ERROR_NONE;
  std::string message;

  // Installs the callback on `device`; this object must outlive it (keep both in one heap object).
  void attach(RTCDevice device) { rtcSetDeviceErrorFunction(device, &EmbreeErrors::record, this); }

  // \throws IoError naming `what` if the device reported an error since it was made.
  void check(RTCDevice device, const std::string& what) {
    const RTCError polled = rtcGetDeviceError(device);
    std::lock_guard<std::mutex> lock(mutex);
    const RTCError err = code != RTC_ERROR_NONE ? code : polled;
    if (err == RTC_ERROR_NONE) return;
    throw IoError(what + ": Embree error " + name(err) + (message.empty() ? "" : " (" + message + ")"));
  }

  static const char* name(RTCError e) {
    switch (e) {
      case RTC_ERROR_NONE: return "none";
      case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
      case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
      case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
      case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
      case RTC_ERROR_CANCELLED: return "cancelled";
      default: return "unknown";
    }
  }

private:
  static void record(void* user, RTCError code, const char* message) {
    auto* self = static_cast<EmbreeErrors*>(user);
    std::lock_guard<std::mutex> lock(self->mutex);
    if (self->code != RTC_ERROR_NONE) return;  // keep the first
    self->code = code;
    self->message = message ? message : "";
  }
};

}  // namespace furrow::detail
