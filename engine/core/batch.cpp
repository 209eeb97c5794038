#include "engine/core/batch.hpp"

#include <algorithm>
#include <stdexcept>

namespace silo {
namespace {

template <class T>
void append(std::vector<T>& to, const std::vector<T>& from) {
    to.insert(to.end(), from.begin(), from.end());
}

}  // namespace

SimState make_batch(const std::vector<SimState>& runs) {
    if (runs.empty()) throw std::invalid_argument("make_batch: no runs");
    SimState b;
    b.dt = runs[0].dt;
    // The largest skin serves every run: its lists hold all their pairs and more, and a pair
    // that is not touching contributes nothing, so a run gives the same bits with any skin that
    // is at least its own (only the rebuilds differ).
    b.skin = 0.0;
    for (const SimState& r : runs) b.skin = std::max(b.skin, r.skin);
    b.step = 0;
    for (const SimState& r : runs) b.step = std::max(b.step, r.step);
    // Forces stay valid if every run's are (a resumed batch): computing them again would
    // advance the tangential springs a second time, and the resume would not be exact.
    b.forces_valid = true;
    int capacity = 0;
    for (const SimState& r : runs) {
        b.forces_valid = b.forces_valid && r.forces_valid;
        if (r.runs.size() != 1) throw std::invalid_argument("make_batch: inputs must be single runs");
        if (r.dt != b.dt) throw std::invalid_argument("make_batch: runs differ in dt");
        capacity = std::max(capacity, r.capacity);
        // The counter of list builds only labels the time series; it never goes back.
        b.rebuilds = std::max(b.rebuilds, r.rebuilds);
    }
    b.capacity = capacity;
    double x_offset = 0.0;
    int first = 0;
    for (std::size_t k = 0; k < runs.size(); ++k) {
        const SimState& r = runs[k];
        RunParams params = r.runs[0];
        const double width = 2.0 * params.silo.silo_radius + 8.0 * (params.shape.radius + params.shape.half_axis);
        params.grid_offset = Vec3{x_offset + 0.5 * width, 0.0, 0.0};
        x_offset += width;
        b.runs.push_back(params);
        const std::int64_t offset = b.step - r.step;
        b.step_offset.push_back(offset);
        append(b.x, r.x); append(b.v, r.v); append(b.L, r.L); append(b.F, r.F); append(b.T, r.T);
        append(b.axis, r.axis); append(b.omega, r.omega); append(b.exit_velocity, r.exit_velocity);
        append(b.ref_end0, r.ref_end0); append(b.ref_end1, r.ref_end1); append(b.q, r.q);
        append(b.status, r.status); append(b.exit_step, r.exit_step); append(b.wall_history, r.wall_history);
        for (int i = 0; i < r.size(); ++i) b.run.push_back(static_cast<int>(k));
        const int n = r.size();
        for (std::size_t i = b.exit_step.size() - n; i < b.exit_step.size(); ++i)
            if (b.exit_step[i] >= 0) b.exit_step[i] += offset;
        const std::size_t base = b.count.size();
        b.count.resize(base + n, 0);
        b.reverse_count.resize(base + n, 0);
        b.partner.resize((base + n) * capacity, 0);
        b.history.resize((base + n) * capacity, zero3());
        b.reverse_slot.resize((base + n) * capacity, 0);
        if (r.capacity > 0 && !r.count.empty()) {
            for (int i = 0; i < n; ++i) {
                const std::size_t gi = base + i;
                b.count[gi] = r.count[i];
                b.reverse_count[gi] = r.reverse_count[i];
                for (int s = 0; s < r.count[i]; ++s) {
                    b.partner[gi * capacity + s] = r.partner[i * r.capacity + s] + first;
                    b.history[gi * capacity + s] = r.history[i * r.capacity + s];
                }
                for (int s = 0; s < r.reverse_count[i]; ++s) {
                    const int slot = r.reverse_slot[i * r.capacity + s];
                    b.reverse_slot[gi * capacity + s] =
                        (slot / r.capacity + first) * capacity + slot % r.capacity;
                }
            }
        }
        first += n;
    }
    if (capacity == 0) {
        b.count.clear(); b.partner.clear(); b.history.clear(); b.reverse_count.clear(); b.reverse_slot.clear();
    }
    return b;
}

SimState extract_run(const SimState& batch, int k) {
    int first = 0, n = 0;
    for (int i = 0; i < batch.size(); ++i) {
        if (batch.run[i] < k)
            ++first;
        else if (batch.run[i] == k)
            ++n;
    }
    SimState r;
    r.runs = {batch.runs.at(k)};
    r.runs[0].grid_offset = zero3();
    r.dt = batch.dt;
    r.skin = batch.skin;
    r.step = own_step(batch, k);
    r.forces_valid = batch.forces_valid;
    r.rebuilds = batch.rebuilds;
    auto slice = [&](const auto& v, std::size_t per) {
        using V = std::decay_t<decltype(v)>;
        return V(v.begin() + first * per, v.begin() + (first + n) * per);
    };
    r.x = slice(batch.x, 1);
    r.v = slice(batch.v, 1);
    r.L = slice(batch.L, 1);
    r.F = slice(batch.F, 1);
    r.T = slice(batch.T, 1);
    r.axis = slice(batch.axis, 1);
    r.omega = slice(batch.omega, 1);
    r.exit_velocity = slice(batch.exit_velocity, 1);
    r.ref_end0 = slice(batch.ref_end0, 1);
    r.ref_end1 = slice(batch.ref_end1, 1);
    r.q = slice(batch.q, 1);
    r.status = slice(batch.status, 1);
    r.exit_step = slice(batch.exit_step, 1);
    const std::int64_t offset = batch.step - r.step;
    for (std::int64_t& e : r.exit_step)
        if (e >= 0) e -= offset;
    r.wall_history = slice(batch.wall_history, kWallSlots);
    r.run.assign(n, 0);
    r.capacity = batch.capacity;
    if (batch.capacity > 0 && !batch.count.empty()) {
        const int cap = batch.capacity;
        r.count = slice(batch.count, 1);
        r.reverse_count = slice(batch.reverse_count, 1);
        r.partner = slice(batch.partner, cap);
        r.history = slice(batch.history, cap);
        r.reverse_slot = slice(batch.reverse_slot, cap);
        for (int i = 0; i < n; ++i) {
            for (int s = 0; s < r.count[i]; ++s) r.partner[i * cap + s] -= first;
            for (int s = 0; s < r.reverse_count[i]; ++s) r.reverse_slot[i * cap + s] -= first * cap;
        }
    }
    return r;
}

}  // namespace silo
