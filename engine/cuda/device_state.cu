#include "engine/cuda/device_state.cuh"

#include <algorithm>

#include "engine/core/batch.hpp"
#include "engine/core/contact_collection.hpp"
#include "engine/core/neighbor_kernels.hpp"
#include "engine/cuda/work_list.cuh"

namespace silo::cuda {

void DeviceState::upload(const SimState& s, int min_capacity) {
    n_ = s.size();
    nruns_ = static_cast<int>(s.runs.size());
    runs_.upload(s.runs);
    bounds_.upload(run_boundaries(s));
    x_.upload(s.x); v_.upload(s.v); L_.upload(s.L); F_.upload(s.F); T_.upload(s.T);
    axis_.upload(s.axis); omega_.upload(s.omega); exit_velocity_.upload(s.exit_velocity);
    ref0_.upload(s.ref_end0); ref1_.upload(s.ref_end1); q_.upload(s.q); run_.upload(s.run);
    status_.upload(s.status); exit_step_.upload(s.exit_step); wall_history_.upload(s.wall_history);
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
    setup_grid(s);
    allocate_lists(std::max(s.capacity, min_capacity));
    if (s.capacity > 0 && !s.count.empty()) upload_lists(s);
    std::vector<unsigned long long> words(kControlWords, 0ULL);
    words[kRebuildForced] = s.capacity > 0 ? 0ULL : 1ULL;
    words[kRebuilds] = static_cast<unsigned long long>(s.rebuilds);
    words[kStepsDone] = static_cast<unsigned long long>(s.step);
    control_.upload(words);
}

void DeviceState::download(SimState& s) const {
    x_.download(s.x); v_.download(s.v); L_.download(s.L); F_.download(s.F); T_.download(s.T);
    axis_.download(s.axis); omega_.download(s.omega); exit_velocity_.download(s.exit_velocity);
    ref0_.download(s.ref_end0); ref1_.download(s.ref_end1); q_.download(s.q); run_.download(s.run);
    status_.download(s.status); exit_step_.download(s.exit_step); wall_history_.download(s.wall_history);
    s.capacity = capacity_;
    count_.download(s.count);
    rev_count_.download(s.reverse_count);
    s.partner = to_particle_major(partner_);
    s.history = to_particle_major(history_);
    s.reverse_slot = to_particle_major(rev_slot_);
    for (int& slot : s.reverse_slot) slot = (slot % n_) * capacity_ + slot / n_;
    const std::vector<unsigned long long> ctl = control_words();
    s.rebuilds = static_cast<std::int64_t>(ctl[kRebuilds]);
    s.step = static_cast<std::int64_t>(ctl[kStepsDone]);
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

bool DeviceState::overflowed(cudaStream_t st) const {
    int overflow = 0;
    check(cudaMemcpyAsync(&overflow, overflow_.data(), sizeof(int), cudaMemcpyDeviceToHost, st), "overflow");
    check(cudaStreamSynchronize(st), "advance");
    return overflow != 0;
}

// The host keeps a particle's slots together (slot i * capacity + k), the device slot k of all
// particles together (slot i + k * n).
template <class T>
std::vector<T> DeviceState::to_particle_major(const DeviceBuffer<T>& d) const {
    std::vector<T> dev, host(static_cast<std::size_t>(n_) * capacity_);
    d.download(dev);
    for (int i = 0; i < n_; ++i)
        for (int k = 0; k < capacity_; ++k) host[i * capacity_ + k] = dev[i + static_cast<std::size_t>(k) * n_];
    return host;
}

void DeviceState::upload_lists(const SimState& s) {
    const std::size_t slots = static_cast<std::size_t>(n_) * capacity_;
    std::vector<int> part(slots, 0), rs(slots, 0);
    std::vector<Vec3> hist(slots, zero3());
    for (int i = 0; i < n_; ++i) {
        for (int k = 0; k < s.count[i]; ++k) {
            part[i + static_cast<std::size_t>(k) * n_] = s.partner[i * s.capacity + k];
            hist[i + static_cast<std::size_t>(k) * n_] = s.history[i * s.capacity + k];
        }
        for (int k = 0; k < s.reverse_count[i]; ++k) {
            const int slot = s.reverse_slot[i * s.capacity + k];
            rs[i + static_cast<std::size_t>(k) * n_] = slot / s.capacity + (slot % s.capacity) * n_;
        }
    }
    count_.upload(s.count); partner_.upload(part); history_.upload(hist);
    rev_count_.upload(s.reverse_count); rev_slot_.upload(rs);
}

// One grid over every run's silo (runs sit side by side, grid_offset apart): each silo's full
// cross-section, the exit zone under the plate and a layer above the highest particle.
void DeviceState::setup_grid(const SimState& s) {
    double range = 0.0, rmax = 0.0;
    for (const RunParams& r : s.runs) {
        range = std::max(range, 2.0 * (r.shape.radius + r.shape.half_axis) + s.skin);
        rmax = std::max(rmax, r.silo.silo_radius);
    }
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (int i = 0; i < s.size(); ++i) {
        const Vec3 g = s.x[i] + s.runs[s.run[i]].grid_offset;
        lo = {std::min(lo.x, g.x), std::min(lo.y, g.y), std::min(lo.z, g.z)};
        hi = {std::max(hi.x, g.x), std::max(hi.y, g.y), std::max(hi.z, g.z)};
    }
    for (const RunParams& r : s.runs) {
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

void DeviceState::save(cudaStream_t st) {
    if (!saved_) saved_ = std::make_unique<Saved>();
    Saved& s = *saved_;
    s.x.copy_from(x_, st); s.v.copy_from(v_, st); s.L.copy_from(L_, st);
    s.F.copy_from(F_, st); s.T.copy_from(T_, st); s.axis.copy_from(axis_, st);
    s.omega.copy_from(omega_, st); s.ev.copy_from(exit_velocity_, st);
    s.r0.copy_from(ref0_, st); s.r1.copy_from(ref1_, st); s.wh.copy_from(wall_history_, st);
    s.hist.copy_from(history_, st); s.q.copy_from(q_, st); s.status.copy_from(status_, st);
    s.es.copy_from(exit_step_, st); s.count.copy_from(count_, st);
    s.partner.copy_from(partner_, st); s.rc.copy_from(rev_count_, st);
    s.rs.copy_from(rev_slot_, st); s.control.copy_from(control_, st);
}

void DeviceState::restore(int capacity, cudaStream_t st) {
    Saved& s = *saved_;
    x_.copy_from(s.x, st); v_.copy_from(s.v, st); L_.copy_from(s.L, st);
    F_.copy_from(s.F, st); T_.copy_from(s.T, st); axis_.copy_from(s.axis, st);
    omega_.copy_from(s.omega, st); exit_velocity_.copy_from(s.ev, st);
    ref0_.copy_from(s.r0, st); ref1_.copy_from(s.r1, st); wall_history_.copy_from(s.wh, st);
    q_.copy_from(s.q, st); status_.copy_from(s.status, st); exit_step_.copy_from(s.es, st);
    control_.copy_from(s.control, st);
    allocate_lists(capacity);
    auto prefix = [&](auto& to, const auto& from) {
        check(cudaMemcpyAsync(to.data(), from.data(), from.bytes(), cudaMemcpyDeviceToDevice, st), "restore");
    };
    prefix(count_, s.count); prefix(partner_, s.partner); prefix(history_, s.hist);
    prefix(rev_count_, s.rc); prefix(rev_slot_, s.rs);
    check(cudaStreamSynchronize(st), "restore");
    saved_.reset();
}

ParticleView DeviceState::particles() const {
    ParticleView p;
    p.n = n_;
    p.x = x_.data(); p.v = v_.data(); p.q = q_.data(); p.L = L_.data(); p.F = F_.data();
    p.T = T_.data(); p.axis = axis_.data(); p.omega = omega_.data(); p.run = run_.data();
    p.status = status_.data(); p.exit_step = exit_step_.data(); p.exit_velocity = exit_velocity_.data();
    p.ref_end0 = ref0_.data(); p.ref_end1 = ref1_.data(); p.displacement2 = disp2_.data();
    p.max_overlap = max_overlap_.data(); p.wall_history = wall_history_.data();
    p.wall_overlap = wall_overlap_.data(); p.wall_force = wall_force_.data(); p.wall_point = wall_point_.data();
    return p;
}

NeighborView DeviceState::lists() const {
    NeighborView nb;
    nb.n = n_;
    nb.capacity = capacity_;
    nb.stride_i = 1;
    nb.stride_k = n_;
    nb.count = count_.data(); nb.partner = partner_.data(); nb.history = history_.data();
    nb.pair_force = pf_.data(); nb.pair_point = pp_.data(); nb.pair_overlap = pov_.data();
    nb.reverse_count = rev_count_.data(); nb.reverse_slot = rev_slot_.data();
    nb.overflow = overflow_.data();
    return nb;
}

NeighborView DeviceState::build_lists() const {
    NeighborView nb = lists();
    nb.count = alt_count_.data(); nb.partner = alt_partner_.data(); nb.history = alt_history_.data();
    return nb;
}

}  // namespace silo::cuda
