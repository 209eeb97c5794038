#include "validation/selftest.hpp"

#include <chrono>
#include <memory>
#include <stdexcept>

#include "engine/core/backend.hpp"
#include "validation/collisions.hpp"
#include "validation/discharge_checks.hpp"
#include "validation/free_rotation.hpp"
#include "validation/incline.hpp"
#include "validation/turntable.hpp"

namespace silo::validation {
namespace {

// The single-particle checks run on one thread: their cost is per step, not per particle.
BackendFactory factory(const SelftestOptions& options) {
    check_backend_name(options.backend);
    return [name = options.backend, device = options.device] { return make_backend(name, 1, device); };
}

}  // namespace

std::vector<SelftestGroup> run_selftest(const SelftestOptions& options,
                                        const std::function<void(const SelftestGroup&)>& on_group) {
    const BackendFactory make = factory(options);
    make();  // fails here, before any check, if the backend is not available
    std::vector<SelftestGroup> groups;
    auto group = [&](const std::string& name, const std::function<Rows()>& body) {
        const auto t0 = std::chrono::steady_clock::now();
        SelftestGroup g{name, body(), 0.0};
        g.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (on_group) on_group(g);
        groups.push_back(std::move(g));
    };

    group("binary collisions", [&] {
        Rows r;
        for (PairGeometry p : {PairGeometry::kSpheresHeadOn, PairGeometry::kRodsSideOn, PairGeometry::kRodsEndOn})
            append(r, pair_collision(*make(), p));
        append(r, restitution_independent_of_speed(*make()));
        append(r, wall_bounce(*make(), WallKind::kSide));
        append(r, wall_bounce(*make(), WallKind::kBottom));
        return r;
    });
    group("incline", [&] {
        Rows r;
        for (double a : kRodStickAngles) append(r, rod_sticks(*make(), a));
        for (double a : kRodSlideAngles) append(r, rod_slides(*make(), a));
        for (double a : kSphereRollAngles) append(r, sphere_rolls(*make(), a));
        for (double a : kSphereSlipAngles) append(r, sphere_slips(*make(), a));
        return r;
    });
    group("turntable", [&] { return sphere_on_turntable(*make()); });
    group("free rotation", [&] {
        Rows r = symmetric_top(*make(), 1e-6, 100000);
        append(r, symmetric_top(*make(), 1e-4, 2000));
        append(r, free_sphere(*make()));
        return r;
    });

    const DischargePlan plan;
    ShortDischarge discharge;
    group("short rotating discharge", [&] {
        discharge = make_short_discharge(options.work_dir, plan.count, plan.settle_seconds, plan.seconds);
        Rows r;
        {
            auto one = make_cpu_backend(1), two = make_cpu_backend(2);
            append(r, backends_agree("CPU 1 vs 2 threads", *one, *two, discharge.start, plan.thread_chunks,
                                     plan.chunk_steps, true));
        }
        if (options.backend == "cuda") {
            auto cpu = make_cpu_backend(1);
            auto gpu = make();
            append(r, backends_agree("CPU vs GPU", *cpu, *gpu, discharge.start, plan.chunks, plan.chunk_steps, false));
        } else {
            r.push_back(skipped("CPU vs GPU", "run with --backend cuda on a machine with a GPU"));
        }
        append(r, resume_equals_uninterrupted(make, discharge.config, options.work_dir, plan.halt, plan.every));
        return r;
    });
    return groups;
}

}  // namespace silo::validation
