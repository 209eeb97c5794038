// OpenMP backend: each step kernel is an `omp parallel for` over particles. Every loop writes
// only its own particle's data, so results do not depend on the thread count.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/core/backend.hpp"
#include "engine/core/contact_collection.hpp"
#include "engine/core/neighbor_kernels.hpp"
#include "engine/core/step_kernels.hpp"
#include "engine/cpu/host_list_build.hpp"
#include "engine/cpu/host_views.hpp"

namespace silo {
namespace {

// Sums over fixed blocks of particles [first, end), then over the blocks in order: the same bits
// for any thread count, and for a run alone or inside a batch.
Diagnostics reduce_diagnostics(const SimState& s, const std::vector<double>& max_overlap,
                               const std::vector<double>& pair_overlap, int first, int end) {
    constexpr int kBlock = 4096;
    std::vector<Diagnostics> blocks;
    for (int b0 = first; b0 < end; b0 += kBlock) {
        Diagnostics d;
        for (int i = b0; i < std::min(end, b0 + kBlock); ++i) {
            if (s.exit_step[i] >= 0) ++d.exited;
            if (!(s.status[i] & kActive)) continue;
            const RunParams& rp = s.runs[s.run[i]];
            ++d.active;
            d.kinetic_translational += 0.5 * rp.shape.mass * norm2(s.v[i]);
            d.kinetic_rotational += rotational_energy(s.axis[i], s.L[i], inertia_of(rp));
            d.max_overlap = std::max(d.max_overlap, max_overlap[i]);
            d.max_overlap_ratio = std::max(d.max_overlap_ratio, max_overlap[i] / (2.0 * rp.shape.radius));
            d.max_height = std::max(d.max_height, s.x[i].z);
            const double sum = s.x[i].x + s.x[i].y + s.x[i].z + s.v[i].x + s.v[i].y + s.v[i].z +
                               s.L[i].x + s.L[i].y + s.L[i].z;
            if (!std::isfinite(sum)) d.finite = false;
            if (!pair_overlap.empty())
                for (int k = 0; k < s.count[i]; ++k) d.pair_contacts += pair_overlap[i * s.capacity + k] > 0.0;
        }
        blocks.push_back(d);
    }
    Diagnostics total = combine(blocks);
    total.rebuilds = s.rebuilds;
    return total;
}

class CpuBackend final : public Backend {
public:
    explicit CpuBackend(int threads) : threads_(threads > 0 ? threads : omp_get_max_threads()) {}

    std::string name() const override { return "cpu"; }

    void upload(const SimState& s) override {
        s_ = s;
        const std::size_t n = s_.x.size();
        displacement2_.assign(n, 0.0);
        max_overlap_.assign(n, 0.0);
        walls_.assign(n);
        size_pair_scratch();
    }

    void download(SimState& s) override { s = s_; }

    void advance(std::int64_t steps) override {
        const int n = s_.size();
        if (!s_.forces_valid) {
            if (s_.capacity == 0) rebuild();
            evaluate_forces(false);
            s_.forces_valid = true;
        }
        const double limit2 = rebuild_limit2(s_.skin);
        for (std::int64_t k = 0; k < steps; ++k) {
            const ParticleView p = particle_view();
            const RunParams* runs = s_.runs.data();
            const double dt = s_.dt;
            const std::int64_t next = s_.step + 1;
            double worst = 0.0;
#pragma omp parallel for schedule(static) num_threads(threads_) reduction(max : worst)
            for (int i = 0; i < n; ++i) {
                begin_step(p, runs, i, dt, next);
                worst = std::max(worst, p.displacement2[i]);
            }
            if (worst > limit2) rebuild();
            evaluate_forces(true);
            s_.step = next;
        }
    }

    std::vector<Diagnostics> run_diagnostics() override {
        const std::vector<int> bounds = run_boundaries(s_);
        std::vector<Diagnostics> out;
        for (std::size_t k = 0; k + 1 < bounds.size(); ++k)
            out.push_back(reduce_diagnostics(s_, max_overlap_, pair_overlap_, bounds[k], bounds[k + 1]));
        return out;
    }

    void exits(std::vector<std::int64_t>& exit_step, std::vector<Vec3>& velocity) override {
        exit_step = s_.exit_step;
        velocity = s_.exit_velocity;
    }

    std::vector<ContactRecord> contacts() override {
        return collect_contacts(s_.size(), s_.capacity, s_.count, s_.partner, pair_overlap_, pair_point_,
                                pair_force_, walls_.overlap, walls_.point,
                                walls_.force);
    }

private:
    ParticleView particle_view() { return host_particle_view(s_, displacement2_.data(), max_overlap_.data(), walls_); }

    NeighborView neighbor_view() {
        return host_neighbor_view(s_, {pair_force_.data(), pair_point_.data(), pair_overlap_.data(), &overflow_});
    }

    void size_pair_scratch() {
        const std::size_t slots = s_.partner.size();
        pair_force_.assign(slots, zero3());
        pair_point_.assign(slots, zero3());
        pair_overlap_.assign(slots, 0.0);
    }

    // Every evaluation stores its contact points (the gather's torques come from them), so the
    // contacts of a recorded step need nothing extra.
    void evaluate_forces(bool kick) {
        const int n = s_.size();
        const ParticleView p = particle_view();
        const NeighborView nb = neighbor_view();
        const RunParams* runs = s_.runs.data();
        const double dt = s_.dt;
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (int i = 0; i < n; ++i) contact_forces(p, nb, runs, i, dt);
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (int i = 0; i < n; ++i) finish_step(p, nb, runs, i, dt, kick);
    }

    void rebuild() {
        lists_.rebuild(s_, particle_view(), threads_, overflow_, [this] { return neighbor_view(); },
                       [](ListPhase) {});
        size_pair_scratch();
    }

    SimState s_;
    int threads_;
    int overflow_ = 0;
    std::vector<double> displacement2_, max_overlap_;
    std::vector<Vec3> pair_force_, pair_point_;
    std::vector<double> pair_overlap_;
    HostWallResults walls_;
    HostListBuilder lists_;
};

}  // namespace

std::unique_ptr<Backend> make_cpu_backend(int threads) {
    return std::make_unique<CpuBackend>(threads);
}

}  // namespace silo
