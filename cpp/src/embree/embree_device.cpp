// Embree's runtime version. Embree 3 (Debian 12) and Embree 4 (Debian 13) differ in
// header path and in some calls; that difference lives in this directory only
// (embree_api.h); embree_backend.cpp is the Scene backend.
#include <gfxcore/build_info.h>

#include "embree/embree_api.h"

#include <cstdio>
#include <stdexcept>
#include <string>

namespace gfxcore {

const char* embree_runtime_version() {
  static const std::string version = [] {
    RTCDevice device = rtcNewDevice("verbose=0");
    if (device == nullptr) {
      throw std::runtime_error("Embree could not create a device (rtcNewDevice returned null)");
    }
    // Encoded as major * 10000 + minor * 100 + patch.
    const long v = static_cast<long>(rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_VERSION));
    rtcReleaseDevice(device);
    char text[32];
    std::snprintf(text, sizeof text, "%ld.%ld.%ld", v / 10000, (v / 100) % 100, v % 100);
    return std::string(text);
  }();
  return version.c_str();
}

}  // namespace gfxcore
