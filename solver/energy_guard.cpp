#include "solver/energy_guard.hpp"

#include "geometry/error.hpp"

#include <vector>

namespace finesse {

EnergyGuardReport guard_energy(std::span<const Vec3> x0, std::span<Vec3> x1, double start_energy,
                               const std::function<double(std::span<const Vec3>)>& energy)
{
    if (x0.size() != x1.size()) throw Error("guard_energy: x0 and x1 differ in size");
    EnergyGuardReport r;
    r.ran = true;
    r.start_energy = start_energy;
    r.response_energy = r.end_energy = energy(x1);
    if (r.response_energy <= start_energy) return r;
    const std::vector<Vec3> response(x1.begin(), x1.end());
    auto move_to = [&](double s) {
        for (std::size_t v = 0; v < x1.size(); ++v) x1[v] = x0[v] + s * (response[v] - x0[v]);
    };
    double s = 1;
    for (int k = 1; k <= ENERGY_GUARD_MAX_HALVINGS; ++k) {
        s *= 0.5;
        move_to(s);
        r.end_energy = energy(x1);
        if (r.end_energy <= start_energy) {
            r.scale = s;
            return r;
        }
    }
    std::copy(x0.begin(), x0.end(), x1.begin());
    r.scale = 0;
    r.end_energy = energy(x1);
    return r;
}

} // namespace finesse
