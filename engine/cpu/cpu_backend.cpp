// OpenMP backend: one pass over the particles a step (engine/cpu/cpu_step.hpp), each thread
// taking a chunk of them (engine/cpu/step_schedule.hpp). Every contact is computed once and every
// sum taken in the shared kernels' order, so results do not depend on the thread count.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/core/backend.hpp"
#include "engine/core/contact_collection.hpp"
#include "engine/core/diagnostics_sum.hpp"
#include "engine/core/host_views.hpp"
#include "engine/core/neighbor_kernels.hpp"
#include "engine/core/step_kernels.hpp"
#include "engine/cpu/boundary_bodies.hpp"
#include "engine/cpu/cpu_pass.hpp"
#include "engine/cpu/cpu_step.hpp"
#include "engine/cpu/spin_barrier.hpp"
#include "engine/cpu/step_schedule.hpp"
#include "engine/lists/host_list_build.hpp"

namespace silo {
namespace {

// Sums over fixed blocks of particles [first, end), then over the blocks in order: the same bits
// for any thread count, and for a run alone or inside a batch.
Diagnostics reduce_diagnostics(const ParticleView& particles, const SimState& state,
                               const std::vector<PairResult>& pairs, int first, int end) {
    constexpr int kBlock = 4096;
    std::vector<Diagnostics> blocks;
    for (int b0 = first; b0 < end; b0 += kBlock) {
        Diagnostics diagnostics;
        for (int i = b0; i < std::min(end, b0 + kBlock); ++i) {
            int touching = 0;
            if (!pairs.empty())
                for (int k = 0; k < state.count[i]; ++k) touching += pairs[i * state.capacity + k].overlap > 0.0;
            add_particle_diagnostics(diagnostics, particles, state.runs.data(), i, touching);
        }
        blocks.push_back(diagnostics);
    }
    Diagnostics total = combine(blocks);
    total.rebuilds = state.rebuilds;
    return total;
}

class CpuBackend final : public Backend {
public:
    CpuBackend(int threads, CpuVectors vectors)
        : threads_(threads > 0 ? threads : omp_get_max_threads()), vectors_(vectors) {}

    std::string name() const override { return "cpu"; }

    void upload(const SimState& state) override {
        s_ = state;
        const std::size_t n = s_.x.size();
        displacement2_.assign(n, 0.0);
        max_overlap_.assign(n, 0.0);
        walls_.assign(n);
        sums_.assign(n, ContactSum{zero3(), zero3(), 0.0});
        const ParticleView particles = particle_view();
        // Both buffers whole: a sphere's step rewrites only its motion.
        for (std::vector<PackedBody>& b : bodies_) {
            b.resize(n);
            for (int i = 0; i < s_.size(); ++i) pack_body(particles, s_.runs.data(), b.data(), i);
        }
        lists_changed();
    }

    void download(SimState& state) override { state = s_; }

    void advance(std::int64_t steps) override {
        if (!s_.forces_valid) {
            if (s_.capacity == 0) rebuild();
            step_pass(false, false, 0);
            s_.forces_valid = true;
        }
        if (steps <= 0) return;
        const double limit2 = rebuild_limit2(s_.skin);
        double worst = begin_all(s_.step + 1);
        for (std::int64_t k = 0; k < steps;) {
            if (worst > limit2) rebuild();
            k += schedule_.chunks() == 1 ? stretch_one_chunk(steps - k, limit2, worst)
                                         : stretch_in_chunks(steps - k, limit2, worst);
        }
    }

    std::vector<Diagnostics> run_diagnostics() override {
        const std::vector<int> bounds = run_boundaries(s_);
        std::vector<Diagnostics> out;
        for (std::size_t k = 0; k + 1 < bounds.size(); ++k)
            out.push_back(reduce_diagnostics(particle_view(), s_, pairs_, bounds[k], bounds[k + 1]));
        return out;
    }

    void exits(std::vector<std::int64_t>& exit_step, std::vector<Vec3>& velocity) override {
        exit_step = s_.exit_step;
        velocity = s_.exit_velocity;
    }

    std::vector<ContactRecord> contacts() override {
        std::vector<Vec3> force(pairs_.size()), point(pairs_.size());
        std::vector<double> overlap(pairs_.size());
        for (std::size_t k = 0; k < pairs_.size(); ++k) {
            force[k] = pairs_[k].force;
            point[k] = pairs_[k].point;
            overlap[k] = pairs_[k].overlap;
        }
        return collect_contacts(s_.size(), s_.capacity, s_.count, s_.partner, overlap, point, force,
                                walls_.overlap, walls_.point, walls_.force);
    }

private:
    ParticleView particle_view() { return host_particle_view(s_, displacement2_.data(), max_overlap_.data(), walls_); }

    // The pair results live in pairs_, not in the view's arrays (the list builder needs none).
    NeighborView neighbor_view() { return host_neighbor_view(s_, {nullptr, nullptr, nullptr, &overflow_}); }

    // After an upload or a rebuild: results sized to the lists, the schedule planned anew (a
    // state without lists gets them, and its schedule, at the first advance).
    void lists_changed() {
        pairs_.assign(s_.partner.size(), PairResult{zero3(), zero3(), 0.0});
        scratch_.resize(threads_);
        for (SphereBlockScratch& b : scratch_) b.size_for(kBlockOwners * s_.capacity);
        if (s_.capacity > 0 && s_.count.size() == s_.x.size()) {
            schedule_.plan(particle_view(), neighbor_view(), s_.runs.data(), s_.skin, threads_);
            chunks_planned();
        }
        reset_chunk_times();
    }

    // After a plan or a rebalance: the partners' chunks' copies of their incoming slots' histories,
    // from the owners' (from then on both are updated alike), and which bodies cross between the
    // chunks.
    void chunks_planned() {
        incoming_history_.resize(schedule_.incoming_end(schedule_.chunks() - 1));
        for (std::size_t c = 0; c < incoming_history_.size(); ++c)
            incoming_history_[c] = s_.history[schedule_.incoming_slot(static_cast<int>(c))];
        const bool spheres_only =
            shape_of_runs(s_.runs.data(), static_cast<int>(s_.runs.size())) == RunShape::kSpheres;
        boundary_.plan(schedule_, s_.partner.data(), s_.size(), spheres_only);
        boundary_primed_ = false;
    }

    void reset_chunk_times() {
        chunk_seconds_.assign(threads_, 0.0);
        steps_timed_ = 0;
    }

    // The first half of step `next` for every particle; the largest squared end displacement.
    double begin_all(std::int64_t next) {
        const int n = s_.size();
        const ParticleView particles = particle_view();
        const RunParams* runs = s_.runs.data();
        const double dt = s_.dt;
        double worst = 0.0;
        boundary_primed_ = false;  // the bodies are packed anew
#pragma omp parallel for schedule(static) num_threads(threads_) reduction(max : worst)
        for (int i = 0; i < n; ++i) {
            begin_step(particles, runs, i, dt, next);
            pack_body(particles, runs, bodies_[current_].data(), i);
            worst = std::max(worst, particles.displacement2[i]);
        }
        return worst;
    }

    // The contacts, the finish (with the kick unless only evaluating the forces) and, with
    // begin_next, the first half of step next_step: each chunk in ascending order, its incoming
    // slots first. Returns the largest squared end displacement of the begun step.
    double step_pass(bool kick, bool begin_next, std::int64_t next_step) {
        const int chunks = schedule_.chunks();
        // One chunk rewrites each body in place (no later particle reads it in the step); several
        // write the other buffer, as another chunk may still read the body of the step's start.
        const int next = chunks == 1 ? current_ : current_ ^ 1;
        const FusedStep step = fused_step(current_, next, kick, begin_next, next_step, schedule_.drop_unlisted());
        double worst = 0.0;
        if (chunks == 1) {
            const ParticleView particles = particle_view();
            worst = cpu_fused_range(particles, neighbor_view(), step, 0, particles.n, particles.n, scratch_[0]);
        } else {
            if (!boundary_primed_) boundary_.prime(step.bodies, parity_);
            boundary_primed_ = begin_next;  // a pass that begins no step leaves the outboxes as they were
#pragma omp parallel for schedule(static, 1) num_threads(threads_) reduction(max : worst)
            for (int t = 0; t < chunks; ++t) worst = std::max(worst, chunk_pass(t, step, parity_));
        }
        if (begin_next) {
            current_ = next;
            parity_ ^= 1;
        }
        schedule_.unlisted_dropped();
        if (chunks > 1 && ++steps_timed_ == kRebalanceSteps) rebalance();
        return worst;
    }

    // What every chunk's pass of a step needs: from the packed bodies of buffer `from`, beginning
    // the next step (if begin_next, step index next_step) into buffer `to`.
    FusedStep fused_step(int from, int to, bool kick, bool begin_next, std::int64_t next_step, bool drop_unlisted) {
        const RunShape run_shape = shape_of_runs(s_.runs.data(), static_cast<int>(s_.runs.size()));
        return FusedStep{s_.runs.data(), run_shape, vectors_, bodies_[from].data(), bodies_[to].data(),
                         sums_.data(), pairs_.data(), !begin_next, schedule_.wall_listed(), drop_unlisted,
                         s_.dt, kick, begin_next, next_step};
    }

    // The pass of `chunk` in a step (with several chunks): the bodies it imports copied from the
    // outboxes of `parity`, its incoming slots, its particles, then the bodies it exports into the
    // outboxes of the next parity. Returns the largest squared end displacement of the begun step.
    double chunk_pass(int chunk, const FusedStep& step, int parity) {
        const double start = omp_get_wtime();
        const ParticleView particles = particle_view();
        const NeighborView lists = neighbor_view();
        const StepSchedule& schedule = schedule_;
        boundary_.gather(chunk, parity);
        FusedStep mine = step;
        mine.ghosts = boundary_.ghosts(chunk);
        mine.ghost_of = boundary_.ghost_of(chunk);
        cpu_incoming_range(particles, lists, mine, schedule.incoming_owners(), schedule.incoming_slots(),
                           incoming_history_.data(), schedule.incoming_begin(chunk), schedule.incoming_end(chunk),
                           scratch_[chunk]);
        const double worst = cpu_fused_range(particles, lists, mine, schedule.chunk_begin(chunk),
                                             schedule.chunk_end(chunk), schedule.chunk_end(chunk), scratch_[chunk]);
        if (step.begin_next) boundary_.publish(chunk, mine.next_bodies, parity ^ 1);
        chunk_seconds_[chunk] += omp_get_wtime() - start;
        return worst;
    }

    void rebalance() {
        if (schedule_.rebalance(neighbor_view(), chunk_seconds_.data(), kRebalanceTolerance)) chunks_planned();
        reset_chunk_times();
    }

    // Steps from s_.step + 1 on with one chunk: at most `most`, each beginning the next but the
    // last of them (advance's last), stopping after one whose largest squared displacement `worst`
    // calls for a rebuild before the next. Returns how many were taken.
    std::int64_t stretch_one_chunk(std::int64_t most, double limit2, double& worst) {
        std::int64_t k = 0;
        do {
            const std::int64_t next = s_.step + 1;
            worst = step_pass(true, k + 1 < most, next + 1);
            s_.step = next;
            ++k;
        } while (k < most && !(worst > limit2));
        return k;
    }

    // stretch_one_chunk with several chunks, in one parallel region: a fork and a join per step cost
    // about as much as the barrier between the steps twice over. Every thread keeps the same
    // account of the steps (buffers, parity, the largest displacement of all chunks, read after
    // the barrier from per-chunk slots of the step's parity, which no thread rewrites before the
    // next barrier), so they stop together; the rebalance, every kRebalanceSteps steps, is done by
    // one thread between two barriers.
    std::int64_t stretch_in_chunks(std::int64_t most, double limit2, double& worst) {
        const int chunks = schedule_.chunks();
        if (!boundary_primed_) boundary_.prime(bodies_[current_].data(), parity_);
        worst_slots_.assign(2 * chunks, PaddedDouble{});
        const bool drop_first = schedule_.drop_unlisted();
        std::int64_t taken = 0;
        double last_worst = 0.0;
#pragma omp parallel num_threads(chunks)
        {
            const int tid = omp_get_thread_num(), team = omp_get_num_threads();
            int from = current_, parity = parity_, timed = steps_timed_;
            for (std::int64_t k = 0;; ++k) {
                const bool begin_next = k + 1 < most;
                const FusedStep step =
                    fused_step(from, from ^ 1, true, begin_next, s_.step + k + 2, drop_first && k == 0);
                for (int t = tid; t < chunks; t += team)
                    worst_slots_[parity * chunks + t].value = chunk_pass(t, step, parity);
                barrier_.wait(team);
                double all = 0.0;
                for (int t = 0; t < chunks; ++t) all = std::max(all, worst_slots_[parity * chunks + t].value);
                if (begin_next) {
                    from ^= 1;
                    parity ^= 1;
                }
                const bool stop = !begin_next || all > limit2;
                if (++timed == kRebalanceSteps) {
                    timed = 0;
#pragma omp single
                    {
                        rebalance();
                        if (!stop) boundary_.prime(bodies_[from].data(), parity);
                    }
                }
                if (stop) {
#pragma omp single nowait
                    {
                        taken = k + 1;
                        last_worst = all;
                        current_ = from;
                        parity_ = parity;
                        steps_timed_ = timed;
                    }
                    break;
                }
            }
        }
        s_.step += taken;
        worst = last_worst;
        boundary_primed_ = false;  // the stretch ends with advance's last step (which begins none) or a rebuild
        schedule_.unlisted_dropped();
        return taken;
    }

    void rebuild() {
        lists_.rebuild(s_, particle_view(), threads_, overflow_, [this] { return neighbor_view(); },
                       [](ListPhase) {});
        lists_changed();
    }

    // Every kRebalanceSteps steps with the same lists, the chunks are re-split by their measured
    // times when the slowest took more than kRebalanceTolerance times the mean (StepSchedule::
    // rebalance): the work estimate alone left one of two threads a third slower than the other.
    static constexpr int kRebalanceSteps = 50;
    static constexpr double kRebalanceTolerance = 1.02;

    SimState s_;
    int threads_;
    CpuVectors vectors_;
    std::vector<double> chunk_seconds_;
    std::vector<SphereBlockScratch> scratch_;  // per thread (cpu_fused_range)
    int steps_timed_ = 0;
    int overflow_ = 0;
    std::vector<double> displacement2_, max_overlap_;
    std::vector<PackedBody> bodies_[2];  // at the step's start (current_) and of the step begun
    int current_ = 0;
    std::vector<Vec3> incoming_history_;  // by incoming slot (StepSchedule)
    BoundaryBodies boundary_;             // the bodies that cross between the chunks
    struct alignas(64) PaddedDouble {
        double value = 0.0;
    };
    std::vector<PaddedDouble> worst_slots_;  // stretch_in_chunks: by parity, then chunk
    SpinBarrier barrier_;                    // stretch_in_chunks: between its steps
    bool boundary_primed_ = false;        // its outboxes of parity_ hold the bodies of current_
    int parity_ = 0;
    std::vector<ContactSum> sums_;
    std::vector<PairResult> pairs_;
    HostWallResults walls_;
    HostListBuilder lists_;
    StepSchedule schedule_;
};

}  // namespace

std::unique_ptr<Backend> make_cpu_backend(int threads, CpuVectors vectors) {
    // AVX2 asked of a CPU without it would stop at the first block with an illegal instruction.
    if (vectors == CpuVectors::kAvx2 && best_cpu_vectors() != CpuVectors::kAvx2) vectors = CpuVectors::kBaseline;
    return std::make_unique<CpuBackend>(threads, vectors);
}

}  // namespace silo
