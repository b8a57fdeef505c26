#pragma once
// The collision stages of a tangled step that a command's runs set (scene
// keys collision.energy_guard and collision.relax_response, scene.hpp):
// `finesse compare` and finesse-bench measure their scenes with and
// without them.

#include "engine/scene.hpp"

namespace finesse {

struct TangledSteps {
    bool energy_guard = CollisionSpec{}.energy_guard;
    bool relax_response = CollisionSpec{}.relax_response;

    void apply(Scene& scene) const
    {
        scene.collision.energy_guard = energy_guard;
        scene.collision.relax_response = relax_response;
    }
};

} // namespace finesse
