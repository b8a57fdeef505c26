#pragma once
// The collision stages of a tangled step that a command's runs set (scene
// keys collision.energy_guard and collision.relax_response, scene.hpp):
// `finesse compare` and finesse-bench measure their scenes with and
// without them.

#include "engine/scene.hpp"

#include <optional>

namespace finesse {

struct TangledSteps {
    /// Unset: the scene's (by default on with ESEF, off with the others).
    std::optional<bool> energy_guard, relax_response;

    void apply(Scene& scene) const
    {
        if (energy_guard) scene.collision.energy_guard = *energy_guard;
        if (relax_response) scene.collision.relax_response = *relax_response;
    }
};

} // namespace finesse
