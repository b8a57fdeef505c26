#include "dch/untangler.hpp"

#include "dch/esef.hpp"
#include "dch/gia.hpp"
#include "dch/icm.hpp"
#include "dch/uir.hpp"
#include "geometry/error.hpp"

namespace finesse {

int64_t UntanglerCounters::at(std::string_view key) const
{
    for (const auto& [name, value] : values)
        if (name == key)
            return value;
    throw Error("untangler counters: no counter '" + std::string(key) + "'");
}

std::unique_ptr<Untangler> make_untangler(const DchSettings& settings, const UntanglerContext& context)
{
    switch (settings.method) {
    case DchMethod::NONE:
        return nullptr;
    case DchMethod::ESEF: {
        const Mesh& all = context.mesh;
        // eps_RG is relative to the mean edge length (thesis 4.2.3), taken
        // in the design uv, which is the rest shape.
        double length = 0;
        for (int32_t t = 0; t < all.triangle_count(); ++t)
            for (int k = 0; k < 3; ++k)
                length += (all.uv_original[all.uv_triangles[t][k]] - all.uv_original[all.uv_triangles[t][(k + 1) % 3]])
                              .norm();
        const double mean_edge = all.triangle_count() > 0 ? length / (3.0 * all.triangle_count()) : 0.0;
        EsefOptions esef;
        esef.gamma = settings.effective_gamma(context.dt);
        esef.green_guard = settings.green_guard;
        esef.fan_rule = settings.fan_rule;
        esef.max_lag = settings.max_lag;
        return std::make_unique<EsefUntangler>(all, context.topology, esef, context.thickness,
                                               settings.eps_rg_relative * mean_edge);
    }
    case DchMethod::GIA:
        return std::make_unique<Gia>(context.topology, context.thickness);
    case DchMethod::ICM:
        return std::make_unique<RepulsiveIcm>(context.topology, context.thickness);
    case DchMethod::UIR:
        return std::make_unique<Uir>(context.topology, context.thickness);
    }
    throw Error("make_untangler: unknown DCH method");
}

} // namespace finesse
