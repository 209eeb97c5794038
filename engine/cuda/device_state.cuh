// The simulation on the device: every array of a SimState, the neighbour lists in the GPU's
// layout (slot k of all particles together), the cell grid, the work list's buffers and the
// control words, with the views the kernels take. Copies in and out, and the snapshot of a chunk's
// start for the retry after a list overflow.
#pragma once

#include <memory>
#include <vector>

#include "engine/core/contact_collection.hpp"
#include "engine/core/sim_state.hpp"
#include "engine/core/state_view.hpp"
#include "engine/cuda/control.cuh"
#include "engine/cuda/device_buffer.cuh"

namespace silo::cuda {

class DeviceState {
public:
    // Takes the arrays, the lists (if built) and the counters of `state`; sizes the grid for its runs.
    void upload(const SimState& state, int min_capacity);
    // The arrays, lists and counters into `state` (its scalars and runs are left as they are).
    void download(SimState& state) const;
    // Exit steps and velocities only.
    void download_exits(std::vector<std::int64_t>& exit_step, std::vector<Vec3>& velocity) const;
    // The contacts of the last evaluation, in the host's particle-major layout.
    std::vector<ContactRecord> contacts() const;

    // Lists of `capacity` slots a particle, emptied.
    void allocate_lists(int capacity);

    // The snapshot of everything a chunk of steps changes, and its restore with lists grown to
    // `capacity` (slot k of particle i sits at i + k * n whatever the capacity, so the saved lists
    // are the prefix of the larger arrays).
    void save(cudaStream_t stream);
    void restore(int capacity, cudaStream_t stream);

    ParticleView particles() const;
    NeighborView lists() const;
    NeighborView build_lists() const;  // where the rebuild writes the new half list before its copy
    Control control() const { return {control_.data(), overflow_.data()}; }
    const CellGridView& grid() const { return grid_; }
    const RunParams* runs() const { return runs_.data(); }
    const int* run_bounds() const { return bounds_.data(); }
    int* cell_count() const { return cell_count_.data(); }
    int* cell_cursor() const { return cell_cursor_.data(); }
    int ncells() const { return ncells_; }
    int n() const { return n_; }
    int nruns() const { return nruns_; }
    int capacity() const { return capacity_; }

    // The work list (work_list.cuh): entries, and the chunk counts and starts of its build.
    int4* work() const { return work_.data(); }
    int* work_chunk_count() const { return work_chunk_count_.data(); }
    int* work_chunk_start() const { return work_chunk_start_.data(); }
    int work_chunks() const;

    bool overflowed(cudaStream_t stream) const;
    void clear_overflow() { overflow_.zero(); }
    std::vector<unsigned long long> control_words() const;

private:
    void setup_grid(const SimState& state);
    void upload_lists(const SimState& state);
    template <class T>
    std::vector<T> to_particle_major(const DeviceBuffer<T>& buffer) const;

    int n_ = 0, nruns_ = 0, capacity_ = 0, ncells_ = 0;
    DeviceBuffer<RunParams> runs_;
    DeviceBuffer<int> bounds_;
    DeviceBuffer<Vec3> x_, v_, L_, F_, T_, axis_, omega_, exit_velocity_, ref0_, ref1_, wall_history_;
    DeviceBuffer<Quat> q_;
    DeviceBuffer<int> run_;
    DeviceBuffer<std::uint8_t> status_;
    DeviceBuffer<std::int64_t> exit_step_;
    DeviceBuffer<double> disp2_, max_overlap_, pov_, wall_overlap_;
    DeviceBuffer<Vec3> wall_force_, wall_point_;
    DeviceBuffer<int> count_, partner_, rev_count_, rev_slot_, alt_count_, alt_partner_;
    DeviceBuffer<Vec3> history_, alt_history_, pf_, pp_;
    DeviceBuffer<int> cell_count_, cell_start_, cell_cursor_, cell_particles_, particle_cell_;
    DeviceBuffer<unsigned long long> control_;
    DeviceBuffer<int> overflow_;
    DeviceBuffer<int4> work_;
    DeviceBuffer<int> work_chunk_count_, work_chunk_start_;
    CellGridView grid_;

    struct Saved {
        DeviceBuffer<Vec3> x, v, L, F, T, axis, omega, ev, r0, r1, wh, hist;
        DeviceBuffer<Quat> q;
        DeviceBuffer<std::uint8_t> status;
        DeviceBuffer<std::int64_t> es;
        DeviceBuffer<int> count, partner, rc, rs;
        DeviceBuffer<unsigned long long> control;
    };
    std::unique_ptr<Saved> saved_;
};

}  // namespace silo::cuda
