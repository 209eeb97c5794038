#include "engine/cuda/device_state.cuh"

#include <algorithm>

#include "engine/core/batch.hpp"
#include "engine/core/contact_collection.hpp"
#include "engine/core/neighbor_kernels.hpp"
#include "engine/cuda/work_list.cuh"

namespace silo::cuda {

void DeviceState::upload(const SimState& state, int min_capacity) {
    n_ = state.size();
    nruns_ = static_cast<int>(state.runs.size());
    runs_.upload(state.runs);
    bounds_.upload(run_boundaries(state));
    x_.upload(state.x);
    v_.upload(state.v);
    L_.upload(state.L);
    F_.upload(state.F);
    T_.upload(state.T);
    axis_.upload(state.axis);
    omega_.upload(state.omega);
    exit_velocity_.upload(state.exit_velocity);
    ref0_.upload(state.ref_end0);
    ref1_.upload(state.ref_end1);
    q_.upload(state.q);
    run_.upload(state.run);
    status_.upload(state.status);
    exit_step_.upload(state.exit_step);
    wall_history_.upload(state.wall_history);
    disp2_.resize(n_); disp2_.zero();
    max_overlap_.resize(n_); max_overlap_.zero();
    for (auto* b : {&wall_force_, &wall_point_}) {
        b->resize(static_cast<std::size_t>(n_) * kWallSlots);
        b->zero();
    }
    wall_overlap_.resize(static_cast<std::size_t>(n_) * kWallSlots);
    wall_overlap_.zero();
    overflow_.resize(1);
    overflow_.zero();
    setup_grid(state);
    allocate_lists(std::max(state.capacity, min_capacity));
    if (state.capacity > 0 && !state.count.empty()) upload_lists(state);
    std::vector<unsigned long long> words(kControlWords, 0ULL);
    words[kRebuildForced] = state.capacity > 0 ? 0ULL : 1ULL;
    words[kRebuilds] = static_cast<unsigned long long>(state.rebuilds);
    words[kStepsDone] = static_cast<unsigned long long>(state.step);
    control_.upload(words);
}

void DeviceState::download(SimState& state) const {
    x_.download(state.x);
    v_.download(state.v);
    L_.download(state.L);
    F_.download(state.F);
    T_.download(state.T);
    axis_.download(state.axis);
    omega_.download(state.omega);
    exit_velocity_.download(state.exit_velocity);
    ref0_.download(state.ref_end0);
    ref1_.download(state.ref_end1);
    q_.download(state.q);
    run_.download(state.run);
    status_.download(state.status);
    exit_step_.download(state.exit_step);
    wall_history_.download(state.wall_history);
    state.capacity = capacity_;
    count_.download(state.count);
    rev_count_.download(state.reverse_count);
    state.partner = to_particle_major(partner_);
    state.history = to_particle_major(history_);
    state.reverse_slot = to_particle_major(rev_slot_);
    for (int& slot : state.reverse_slot) slot = (slot % n_) * capacity_ + slot / n_;
    const std::vector<unsigned long long> ctl = control_words();
    state.rebuilds = static_cast<std::int64_t>(ctl[kRebuilds]);
    state.step = static_cast<std::int64_t>(ctl[kStepsDone]);
}

void DeviceState::download_exits(std::vector<std::int64_t>& exit_step, std::vector<Vec3>& velocity) const {
    exit_step_.download(exit_step);
    exit_velocity_.download(velocity);
}

std::vector<ContactRecord> DeviceState::contacts() const {
    std::vector<int> count;
    std::vector<double> wov;
    std::vector<Vec3> wp, wf;
    count_.download(count); wall_overlap_.download(wov); wall_point_.download(wp); wall_force_.download(wf);
    return collect_contacts(n_, capacity_, count, to_particle_major(partner_), to_particle_major(pov_),
                            to_particle_major(pp_), to_particle_major(pf_), wov, wp, wf);
}

std::vector<unsigned long long> DeviceState::control_words() const {
    std::vector<unsigned long long> ctl;
    control_.download(ctl);
    return ctl;
}

bool DeviceState::overflowed(cudaStream_t stream) const {
    int overflow = 0;
    check(cudaMemcpyAsync(&overflow, overflow_.data(), sizeof(int), cudaMemcpyDeviceToHost, stream), "overflow");
    check(cudaStreamSynchronize(stream), "advance");
    return overflow != 0;
}

// The host keeps a particle's slots together (slot i * capacity + k), the device slot k of all
// particles together (slot i + k * n).
template <class T>
std::vector<T> DeviceState::to_particle_major(const DeviceBuffer<T>& buffer) const {
    std::vector<T> dev, host(static_cast<std::size_t>(n_) * capacity_);
    buffer.download(dev);
    for (int i = 0; i < n_; ++i)
        for (int k = 0; k < capacity_; ++k) host[i * capacity_ + k] = dev[i + static_cast<std::size_t>(k) * n_];
    return host;
}

void DeviceState::upload_lists(const SimState& state) {
    const std::size_t slots = static_cast<std::size_t>(n_) * capacity_;
    std::vector<int> part(slots, 0), rs(slots, 0);
    std::vector<Vec3> hist(slots, zero3());
    for (int i = 0; i < n_; ++i) {
        for (int k = 0; k < state.count[i]; ++k) {
            part[i + static_cast<std::size_t>(k) * n_] = state.partner[i * state.capacity + k];
            hist[i + static_cast<std::size_t>(k) * n_] = state.history[i * state.capacity + k];
        }
        for (int k = 0; k < state.reverse_count[i]; ++k) {
            const int slot = state.reverse_slot[i * state.capacity + k];
            rs[i + static_cast<std::size_t>(k) * n_] = slot / state.capacity + (slot % state.capacity) * n_;
        }
    }
    count_.upload(state.count);
    partner_.upload(part);
    history_.upload(hist);
    rev_count_.upload(state.reverse_count);
    rev_slot_.upload(rs);
}

// One grid over every run's silo (runs sit side by side, grid_offset apart): each silo's full
// cross-section, the exit zone under the plate and a layer above the highest particle.
void DeviceState::setup_grid(const SimState& state) {
    double range = 0.0, rmax = 0.0;
    for (const RunParams& r : state.runs) {
        range = std::max(range, 2.0 * (r.shape.radius + r.shape.half_axis) + state.skin);
        rmax = std::max(rmax, r.silo.silo_radius);
    }
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (int i = 0; i < state.size(); ++i) {
        const Vec3 g = state.x[i] + state.runs[state.run[i]].grid_offset;
        lo = {std::min(lo.x, g.x), std::min(lo.y, g.y), std::min(lo.z, g.z)};
        hi = {std::max(hi.x, g.x), std::max(hi.y, g.y), std::max(hi.z, g.z)};
    }
    for (const RunParams& r : state.runs) {
        lo = {std::min(lo.x, r.grid_offset.x - rmax - range), std::min(lo.y, r.grid_offset.y - rmax - range),
              std::min(lo.z, -2.0 * range)};
        hi = {std::max(hi.x, r.grid_offset.x + rmax + range), std::max(hi.y, r.grid_offset.y + rmax + range),
              std::max(hi.z, range)};
    }
    hi.z += range;
    size_cell_grid(grid_, lo, hi, range, n_);
    ncells_ = grid_.nx * grid_.ny * grid_.nz;
    cell_count_.resize(ncells_);
    cell_start_.resize(ncells_ + 1);
    cell_cursor_.resize(ncells_);
    cell_particles_.resize(n_);
    particle_cell_.resize(n_);
    grid_.cell_start = cell_start_.data();
    grid_.cell_particles = cell_particles_.data();
    grid_.particle_cell = particle_cell_.data();
}

void DeviceState::allocate_lists(int capacity) {
    capacity_ = capacity;
    const std::size_t slots = static_cast<std::size_t>(n_) * capacity_;
    for (auto* b : {&count_, &rev_count_, &alt_count_}) { b->resize(n_); b->zero(); }
    for (auto* b : {&partner_, &rev_slot_, &alt_partner_}) { b->resize(slots); b->zero(); }
    for (auto* b : {&history_, &alt_history_, &pf_, &pp_}) { b->resize(slots); b->zero(); }
    pov_.resize(slots); pov_.zero();
    work_.resize(static_cast<std::size_t>(n_) * contact_columns(lists()));
    work_chunk_count_.resize(work_chunks());
    work_chunk_start_.resize(work_chunks() + 1);
}

int DeviceState::work_chunks() const { return silo::cuda::work_chunks(lists(), blocks_for(n_), kThreads); }

void DeviceState::save(cudaStream_t stream) {
    if (!saved_) saved_ = std::make_unique<Saved>();
    Saved& s = *saved_;
    s.x.copy_from(x_, stream);
    s.v.copy_from(v_, stream);
    s.L.copy_from(L_, stream);
    s.F.copy_from(F_, stream);
    s.T.copy_from(T_, stream);
    s.axis.copy_from(axis_, stream);
    s.omega.copy_from(omega_, stream);
    s.ev.copy_from(exit_velocity_, stream);
    s.r0.copy_from(ref0_, stream);
    s.r1.copy_from(ref1_, stream);
    s.wh.copy_from(wall_history_, stream);
    s.hist.copy_from(history_, stream);
    s.q.copy_from(q_, stream);
    s.status.copy_from(status_, stream);
    s.es.copy_from(exit_step_, stream);
    s.count.copy_from(count_, stream);
    s.partner.copy_from(partner_, stream);
    s.rc.copy_from(rev_count_, stream);
    s.rs.copy_from(rev_slot_, stream);
    s.control.copy_from(control_, stream);
}

void DeviceState::restore(int capacity, cudaStream_t stream) {
    Saved& s = *saved_;
    x_.copy_from(s.x, stream);
    v_.copy_from(s.v, stream);
    L_.copy_from(s.L, stream);
    F_.copy_from(s.F, stream);
    T_.copy_from(s.T, stream);
    axis_.copy_from(s.axis, stream);
    omega_.copy_from(s.omega, stream);
    exit_velocity_.copy_from(s.ev, stream);
    ref0_.copy_from(s.r0, stream);
    ref1_.copy_from(s.r1, stream);
    wall_history_.copy_from(s.wh, stream);
    q_.copy_from(s.q, stream);
    status_.copy_from(s.status, stream);
    exit_step_.copy_from(s.es, stream);
    control_.copy_from(s.control, stream);
    allocate_lists(capacity);
    auto prefix = [&](auto& to, const auto& from) {
        check(cudaMemcpyAsync(to.data(), from.data(), from.bytes(), cudaMemcpyDeviceToDevice, stream), "restore");
    };
    prefix(count_, s.count); prefix(partner_, s.partner); prefix(history_, s.hist);
    prefix(rev_count_, s.rc); prefix(rev_slot_, s.rs);
    check(cudaStreamSynchronize(stream), "restore");
    saved_.reset();
}

ParticleView DeviceState::particles() const {
    ParticleView particles;
    particles.n = n_;
    particles.x = x_.data();
    particles.v = v_.data();
    particles.q = q_.data();
    particles.L = L_.data();
    particles.F = F_.data();
    particles.T = T_.data();
    particles.axis = axis_.data();
    particles.omega = omega_.data();
    particles.run = run_.data();
    particles.status = status_.data();
    particles.exit_step = exit_step_.data();
    particles.exit_velocity = exit_velocity_.data();
    particles.ref_end0 = ref0_.data();
    particles.ref_end1 = ref1_.data();
    particles.displacement2 = disp2_.data();
    particles.max_overlap = max_overlap_.data();
    particles.wall_history = wall_history_.data();
    particles.wall_overlap = wall_overlap_.data();
    particles.wall_force = wall_force_.data();
    particles.wall_point = wall_point_.data();
    return particles;
}

NeighborView DeviceState::lists() const {
    NeighborView lists;
    lists.n = n_;
    lists.capacity = capacity_;
    lists.stride_i = 1;
    lists.stride_k = n_;
    lists.count = count_.data();
    lists.partner = partner_.data();
    lists.history = history_.data();
    lists.pair_force = pf_.data();
    lists.pair_point = pp_.data();
    lists.pair_overlap = pov_.data();
    lists.reverse_count = rev_count_.data();
    lists.reverse_slot = rev_slot_.data();
    lists.overflow = overflow_.data();
    return lists;
}

NeighborView DeviceState::build_lists() const {
    NeighborView nb = lists();
    nb.count = alt_count_.data(); nb.partner = alt_partner_.data(); nb.history = alt_history_.data();
    return nb;
}

}  // namespace silo::cuda
