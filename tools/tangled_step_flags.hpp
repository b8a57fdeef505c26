#pragma once
// The command-line flags of TangledSteps, for the two programs that take
// them (finesse compare, finesse-bench). Kept out of tangled_steps.hpp so
// that the code the tests share does not need CLI11.

#include "tools/tangled_steps.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace finesse {

/// --energy-guard, --no-energy-guard, --relax-response and
/// --no-relax-response on `app`, setting `tangled` for the runs `where`
/// names.
inline void add_tangled_step_flags(CLI::App& app, TangledSteps& tangled, const std::string& where)
{
    app.add_flag_function("--energy-guard", [&tangled](int64_t) { tangled.energy_guard = true; },
                          "collision.energy_guard true in " + where);
    app.add_flag_function("--no-energy-guard", [&tangled](int64_t) { tangled.energy_guard = false; },
                          "collision.energy_guard false in " + where);
    app.add_flag_function("--relax-response", [&tangled](int64_t) { tangled.relax_response = true; },
                          "collision.relax_response true in " + where);
    app.add_flag_function("--no-relax-response", [&tangled](int64_t) { tangled.relax_response = false; },
                          "collision.relax_response false in " + where);
}

} // namespace finesse
