#pragma once
// The ESEF settings finesse-bench's untangling runs (--untangle,
// --untangle-family, --explain-stall) set on every scene they build, so
// that one command line measures a setting against the defaults.

#include "dch/settings.hpp"
#include "engine/scene.hpp"
#include "tools/tangled_steps.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

namespace finesse::bench {

struct UntangleOverrides {
    FanRule fan_rule = DchSettings{}.fan_rule;
    GreenGuard green_guard = DchSettings{}.green_guard;
    double max_lag = DchSettings{}.max_lag;
    bool ll_corridors = DchSettings{}.ll_corridors;
    double loop_bending = DchSettings{}.loop_bending;
    int32_t loop_bending_rings = DchSettings{}.loop_bending_rings;
    double loop_bending_growth = DchSettings{}.loop_bending_growth;
    TangledSteps tangled;  ///< the collision stages of tangled steps

    void apply(Scene& scene) const
    {
        scene.dch.fan_rule = fan_rule;
        scene.dch.green_guard = green_guard;
        scene.dch.max_lag = max_lag;
        scene.dch.ll_corridors = ll_corridors;
        scene.dch.loop_bending = loop_bending;
        scene.dch.loop_bending_rings = loop_bending_rings;
        scene.dch.loop_bending_growth = loop_bending_growth;
        scene.dch.loop_bending_max = std::max(scene.dch.loop_bending_max, loop_bending);
        tangled.apply(scene);
    }

    /// "fan rule strict, green guard off, max_lag 2, corridors on, energy
    /// guard on, relaxation on": a benchmark heading's settings (the runs
    /// are ESEF's, so an unset collision stage is on).
    std::string describe() const
    {
        char lag[32], bending[96];
        std::snprintf(lag, sizeof lag, "%g", max_lag);
        std::snprintf(bending, sizeof bending, "%g x over %d ring(s), growing %g x while stalled", loop_bending,
                      loop_bending_rings, loop_bending_growth);
        return std::string("fan rule ") + to_string(fan_rule) + ", green guard " + to_string(green_guard) +
               ", max_lag " + lag + ", corridors " + (ll_corridors ? "on" : "off") + ", loop bending " +
               (loop_bending == 1 ? std::string("off") : std::string(bending)) + ", energy guard " +
               (tangled.energy_guard.value_or(true) ? "on" : "off") + ", relaxation " +
               (tangled.relax_response.value_or(true) ? "on" : "off");
    }
};

} // namespace finesse::bench
