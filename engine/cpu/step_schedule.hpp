// Who computes what in the CPU backend's step (engine/cpu/cpu_step.hpp), set at each list build:
// contiguous chunks of particles, one per thread, of about equal work; the cross slots (pair
// slots whose partner lies beyond the owner's chunk) and, per chunk, those whose partner it holds
// ("incoming", computed again there for the partners' sums), in the order their reactions enter
// the partners' sums; and the wall slots of each particle that can touch before the next listing.
// None of it changes a result: a contact gives the same bits from the same inputs, whoever
// computes it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "engine/core/step_kernels.hpp"

namespace silo {

class StepSchedule {
public:
    // Lists from the `particles` and their `lists` for `chunks` threads.
    void plan(const ParticleView& particles, const NeighborView& lists, const RunParams* runs, double skin,
              int chunks) {
        const int n = particles.n;
        list_walls(particles, runs, skin);
        split(particles, lists, n, chunks);
        collect_cross_slots(lists);
        drop_unlisted_ = true;
    }

    // New chunk bounds from the seconds each chunk's pass took since the last plan or rebalance
    // (`seconds[c]`, c < chunks()), when the slowest chunk took more than `tolerance` times the
    // mean: each particle's weight is scaled by its chunk's time over its chunk's weight, so that
    // the next split gives every thread the same measured share. The estimate misses much (where
    // partners' bodies are in cache, which particles touch); the correction stays with the
    // particle indices across later plans. Returns whether the bounds moved. No result depends on
    // the bounds.
    bool rebalance(const NeighborView& lists, const double* seconds, double tolerance) {
        const int c_count = chunks();
        double mean = 0.0, slowest = 0.0;
        for (int c = 0; c < c_count; ++c) {
            mean += seconds[c] / c_count;
            slowest = std::max(slowest, seconds[c]);
        }
        if (c_count < 2 || !(slowest > tolerance * mean)) return false;
        const int n = static_cast<int>(estimate_.size());
        for (int c = 0; c < c_count; ++c) {
            double weight = 0.0;
            for (int i = bounds_[c]; i < bounds_[c + 1]; ++i) weight += estimate_[i] * correction_[i];
            if (weight <= 0.0 || !(seconds[c] > 0.0)) continue;
            const double scale = seconds[c] / weight;
            for (int i = bounds_[c]; i < bounds_[c + 1]; ++i) correction_[i] *= scale;
        }
        double total = 0.0;  // keep the corrections near 1
        for (int i = 0; i < n; ++i) total += correction_[i];
        if (total > 0.0)
            for (int i = 0; i < n; ++i) correction_[i] *= n / total;
        const std::vector<int> before = bounds_;
        split_weights(n, c_count);
        collect_cross_slots(lists);
        return bounds_ != before;
    }

    int chunks() const { return static_cast<int>(bounds_.size()) - 1; }
    int chunk_begin(int chunk) const { return bounds_[chunk]; }
    int chunk_end(int chunk) const { return bounds_[chunk + 1]; }

    // The cross slots (partner beyond the owner's chunk), by owner.
    int cross_slot(int index) const { return cross_[index]; }
    std::size_t cross_slots() const { return cross_.size(); }

    // The cross slots whose partner lies in `chunk`, by partner, then by owner (both ascending):
    // the order their reactions enter the partners' sums.
    int incoming_begin(int chunk) const { return incoming_bounds_[chunk]; }
    int incoming_end(int chunk) const { return incoming_bounds_[chunk + 1]; }
    int incoming_slot(int index) const { return incoming_[index]; }
    const int* incoming_slots() const { return incoming_.data(); }
    const int* incoming_owners() const { return incoming_owner_.data(); }

    const unsigned* wall_listed() const { return wall_listed_.data(); }
    // True until one evaluation after the listing has dropped the unlisted wall slots.
    bool drop_unlisted() const { return drop_unlisted_; }
    void unlisted_dropped() { drop_unlisted_ = false; }

private:
    void list_walls(const ParticleView& particles, const RunParams* runs, double skin) {
        const double margin = wall_list_margin(skin);
        wall_listed_.assign(particles.n, 0u);
        for (int i = 0; i < particles.n; ++i) {
            if (!is_active_particle(particles, i)) continue;
            const RunParams& params = runs[particles.run[i]];
            const BodyState b = body_of(particles, params, i);
            unsigned mask = 0;
            for (int k = 0; k < kWallSlots; ++k)
                if (wall_slot_in_reach(params.silo, b, k, margin)) mask |= 1u << k;
            wall_listed_[i] = mask;
        }
    }

    // Chunk bounds at equal shares of each particle's weight: an estimate of its work (its pair
    // slots, where it runs the contact law and adds the reactions, and its listed wall slots)
    // times the correction learned from the chunks' measured times (rebalance).
    void split(const ParticleView& particles, const NeighborView& lists, int n, int chunks) {
        estimate_.assign(n, 1.0);
        if (correction_.size() != static_cast<std::size_t>(n)) correction_.assign(n, 1.0);
        for (int i = 0; i < n; ++i) {
            const int walls = __builtin_popcount(wall_listed_[i]);
            if (is_active_particle(particles, i)) estimate_[i] = 2.0 + 4.0 * lists.count[i] + 4.0 * walls;
        }
        split_weights(n, chunks);
    }

    void split_weights(int n, int chunks) {
        std::vector<double> prefix(n + 1, 0.0);
        for (int i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + estimate_[i] * correction_[i];
        bounds_.assign(chunks + 1, n);
        bounds_[0] = 0;
        for (int c = 1; c < chunks; ++c) {
            const double share = prefix[n] * c / chunks;
            bounds_[c] = static_cast<int>(std::lower_bound(prefix.begin(), prefix.end(), share) - prefix.begin());
            bounds_[c] = std::clamp(bounds_[c], bounds_[c - 1], n);
        }
    }

    void collect_cross_slots(const NeighborView& lists) {
        cross_.clear();
        std::vector<int> owner_of;  // by cross slot
        const int n = bounds_.back();
        std::vector<int> first_of_partner(n + 1, 0);  // counted, then where each partner's entries begin
        for (int c = 0; c < chunks(); ++c)
            for (int i = bounds_[c]; i < bounds_[c + 1]; ++i)
                for (int k = 0; k < lists.count[i]; ++k) {
                    const int slot = slot_of(lists, i, k);
                    if (lists.partner[slot] >= bounds_[c + 1]) {
                        cross_.push_back(slot);
                        owner_of.push_back(i);
                        ++first_of_partner[lists.partner[slot] + 1];
                    }
                }
        // By partner, then by owner: a counting sort over the partners, stable in the cross
        // slots' order (ascending owners); a re-split replans this on one thread.
        for (int j = 0; j < n; ++j) first_of_partner[j + 1] += first_of_partner[j];
        incoming_.assign(cross_.size(), 0);
        incoming_owner_.assign(cross_.size(), 0);
        std::vector<int> next = first_of_partner;
        for (std::size_t c = 0; c < cross_.size(); ++c) {
            const int at = next[lists.partner[cross_[c]]]++;
            incoming_[at] = cross_[c];
            incoming_owner_[at] = owner_of[c];
        }
        incoming_bounds_.assign(chunks() + 1, static_cast<int>(incoming_.size()));
        for (int t = 0; t < chunks(); ++t) incoming_bounds_[t] = first_of_partner[bounds_[t]];
    }

    std::vector<int> bounds_{0, 0};
    std::vector<int> cross_;
    std::vector<int> incoming_, incoming_owner_, incoming_bounds_{0, 0};
    std::vector<unsigned> wall_listed_;
    std::vector<double> estimate_, correction_;  // per particle: work estimate, learned correction
    bool drop_unlisted_ = true;
};

}  // namespace silo
