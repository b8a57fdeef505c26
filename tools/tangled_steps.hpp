#pragma once
// The collision stages of a tangled step that a command's runs set (scene
// keys collision.energy_guard and collision.relax_response, scene.hpp):
// `finesse compare` and finesse-bench measure their scenes with and
// without them.

#include "engine/scene.hpp"

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

namespace finesse {

struct TangledSteps {
    /// Unset: the scene's (by default on with ESEF, off with the others).
    std::optional<bool> energy_guard, relax_response;

    void apply(Scene& scene) const
    {
        if (energy_guard) scene.collision.energy_guard = *energy_guard;
        if (relax_response) scene.collision.relax_response = *relax_response;
    }

    /// --energy-guard, --no-energy-guard, --relax-response and
    /// --no-relax-response on `app`, for the runs `where` names.
    void add_flags(CLI::App& app, const std::string& where)
    {
        app.add_flag_function("--energy-guard", [this](int64_t) { energy_guard = true; },
                              "collision.energy_guard true in " + where);
        app.add_flag_function("--no-energy-guard", [this](int64_t) { energy_guard = false; },
                              "collision.energy_guard false in " + where);
        app.add_flag_function("--relax-response", [this](int64_t) { relax_response = true; },
                              "collision.relax_response true in " + where);
        app.add_flag_function("--no-relax-response", [this](int64_t) { relax_response = false; },
                              "collision.relax_response false in " + where);
    }
};

} // namespace finesse
