// Coarse graining of snapshots: one with a CoarseGrainer (the kernel tables and lattices kept
// between snapshots), coarse_grain (one workspace kept per thread), and the time average of
// many in parallel. The method: cg_internal.hpp and docs/analysis-coarse-graining.md.
#include "analysis/coarse_graining.hpp"

#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <utility>

#include "analysis/cg_internal.hpp"

namespace silo::analysis {

using namespace cg_internal;

// The kernel tables and both lattices, kept between snapshots: allocating and first touching
// the ~5 MB of lattice for every snapshot would cost a third of the time.
struct CoarseGrainer::Workspace {
    explicit Workspace(const CgOptions& options)
        : options(options),
          grid(checked_grid(options)),
          width(options.kernel_width()),
          cutoff(options.cutoff_distance()),
          kernel(grid, width, cutoff),
          particle_lattice(kernel),
          contact_lattice(kernel) {
        for (int points = 1; points < static_cast<int>(rules.size()); ++points)
            rules[points] = detail::gauss_legendre_01(points);
    }

    const detail::LineRule& rule(int points) {
        if (points < static_cast<int>(rules.size())) return rules[points];
        extra_rule = detail::gauss_legendre_01(points);
        return extra_rule;
    }

    CgOptions options;
    CgGrid grid;  // the kernel refers to it
    double width, cutoff;
    AzimuthalKernel kernel;
    RadialLattice<kParticleComponents> particle_lattice;
    RadialLattice<kContactComponents> contact_lattice;
    std::array<detail::LineRule, 9> rules;  // Gauss-Legendre rules by number of points
    detail::LineRule extra_rule;            // for line_points > 8
    std::vector<double> particle_sums, contact_sums;  // stage-2 results, [node][component]
};

CoarseGrainer::CoarseGrainer(const CgOptions& options)
    : workspace_(std::make_unique<Workspace>(options)) {}

CoarseGrainer::~CoarseGrainer() = default;
CoarseGrainer::CoarseGrainer(CoarseGrainer&&) noexcept = default;
CoarseGrainer& CoarseGrainer::operator=(CoarseGrainer&&) noexcept = default;

CgFields CoarseGrainer::operator()(const CgSnapshot& snapshot) {
    CgFields fields;
    (*this)(snapshot, fields);
    return fields;
}

void CoarseGrainer::operator()(const CgSnapshot& snapshot, CgFields& fields) {
    Workspace& ws = *workspace_;
    ws.particle_lattice.clear();
    for (const CgParticle& p : snapshot.particles) deposit_particle(ws.particle_lattice, p);

    ws.contact_lattice.clear();
    for (const CgContact& c : snapshot.contacts) {
        const Branch br = contact_branch(snapshot, c);
        const int points = line_points_for(ws.options, br.b.norm(), ws.width);
        deposit_contact(ws.contact_lattice, br, ws.rule(points));
    }

    ws.particle_lattice.convolve(kParticleHarmonic, ws.particle_sums);
    ws.contact_lattice.convolve(kContactHarmonic, ws.contact_sums);
    fields.grid = ws.grid;
    fields.width = ws.width;
    fields.cutoff = ws.cutoff;
    resize_fields(fields);
    copy_sums(ws.particle_sums, ws.contact_sums, fields);
    fields.snapshot_count = 1;
    fields.time = fields.time_first = fields.time_last = snapshot.time;
    finalize_fields(fields);
}

CgFields coarse_grain(const CgSnapshot& snapshot, const CgOptions& options) {
    // Setting a workspace up costs about as much as a snapshot (mostly the first touch of its
    // memory), so each thread keeps the last one and reuses it while the options stay the same.
    thread_local std::optional<std::pair<CgOptions, CoarseGrainer>> cache;
    if (!cache || !(cache->first == options)) cache.emplace(options, CoarseGrainer(options));
    return cache->second(snapshot);
}

CgFields coarse_grain_average(std::span<const CgSnapshot> snapshots, const CgOptions& options) {
    CgAverager averager(options);  // validates the options
    // Blocks bound the memory held; inside a block the snapshots run in parallel (one workspace
    // per thread), and they are added in order afterwards, so the sum is the same for any thread
    // count. An exception cannot leave an OpenMP region: the first is kept and rethrown.
    constexpr std::size_t kBlock = 16;
    std::vector<CgFields> block(kBlock);
    std::exception_ptr error;
#pragma omp parallel
    {
        std::optional<CoarseGrainer> grain;
        detail::capture_exception(error, [&] { grain.emplace(options); });
        for (std::size_t start = 0; start < snapshots.size(); start += kBlock) {
            const long count = static_cast<long>(std::min(kBlock, snapshots.size() - start));
#pragma omp for schedule(dynamic, 1)
            for (long k = 0; k < count; ++k)
                if (grain) detail::capture_exception(error, [&] { (*grain)(snapshots[start + k], block[k]); });
#pragma omp single
            if (!error)
                for (long k = 0; k < count; ++k) averager.add(block[k]);
        }
    }
    if (error) std::rethrow_exception(error);
    return averager.result();
}

namespace detail {

void capture_exception(std::exception_ptr& first, const std::function<void()>& work) {
    try {
        work();
    } catch (...) {
#pragma omp critical(silo_cg_capture_exception)
        if (!first) first = std::current_exception();
    }
}

}  // namespace detail

}  // namespace silo::analysis
