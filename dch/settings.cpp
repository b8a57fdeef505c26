#include "dch/settings.hpp"

#include "geometry/error.hpp"

#include <cmath>

namespace finesse {

const char* to_string(DchMethod method)
{
    switch (method) {
    case DchMethod::NONE: return "none";
    case DchMethod::ESEF: return "esef";
    case DchMethod::GIA: return "gia";
    case DchMethod::ICM: return "icm";
    case DchMethod::UIR: return "uir";
    }
    return "unknown";
}

const char* to_string(GreenGuard guard)
{
    switch (guard) {
    case GreenGuard::OFF: return "off";
    case GreenGuard::COUNT: return "count";
    case GreenGuard::VERTICES: return "vertices";
    }
    return "unknown";
}

const char* to_string(FanRule rule)
{
    switch (rule) {
    case FanRule::STRICT: return "strict";
    case FanRule::PREDICTED: return "predicted";
    }
    return "unknown";
}

FanRule parse_fan_rule(const std::string& name)
{
    if (name == "strict") return FanRule::STRICT;
    if (name == "predicted") return FanRule::PREDICTED;
    throw Error("unknown fan rule '" + name + "' (known: strict, predicted)");
}

GreenGuard parse_green_guard(const std::string& name)
{
    if (name == "off") return GreenGuard::OFF;
    if (name == "count") return GreenGuard::COUNT;
    if (name == "vertices") return GreenGuard::VERTICES;
    throw Error("unknown green guard '" + name + "' (known: off, count, vertices)");
}

DchMethod parse_dch_method(const std::string& name)
{
    if (name == "none") return DchMethod::NONE;
    if (name == "esef") return DchMethod::ESEF;
    if (name == "gia") return DchMethod::GIA;
    if (name == "icm") return DchMethod::ICM;
    if (name == "uir") return DchMethod::UIR;
    throw Error("unknown DCH method '" + name + "' (known: none, esef, gia, icm, uir)");
}

double gamma_min(double dt)
{
    constexpr double GAMMA_AT_REFERENCE = 0.8;  // thesis 6.3 and Appendix D
    constexpr double REFERENCE_DT = 0.02;       // s
    return std::pow(GAMMA_AT_REFERENCE, dt / REFERENCE_DT);
}

} // namespace finesse
