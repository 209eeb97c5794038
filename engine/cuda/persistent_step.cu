#include "engine/cuda/persistent_step.cuh"

#include <cooperative_groups.h>

#include <algorithm>

#include "engine/cuda/gpu_step.hpp"
#include "engine/cuda/work_list.cuh"

namespace silo::cuda {
namespace {

namespace cg = cooperative_groups;

// The persistent kernel's blocks: 4 of 128 threads per SM (128 registers a thread). The same
// threads in fewer, larger blocks make a grid barrier cheaper (fewer blocks to gather); the
// figures of each shape are in docs/decisions/cuda-step-scheme.md.
constexpr int kPersistentThreads = 128;
constexpr int kPersistentBlocksPerSm = 4;

__global__ void k_begin(ParticleView particles, const RunParams* runs, double dt, Control control) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    double d2 = 0.0;
    if (i < particles.n) {
        begin_step(particles, runs, i, dt, static_cast<std::int64_t>(control.steps_done()) + 1);
        d2 = particles.displacement2[i];
    }
    max_displacement_into(&control.begin_displacement2(), d2);
}

__device__ bool first_thread_of_grid() {
    return blockIdx.x == 0 && blockIdx.y == 0 && threadIdx.x == 0;
}

// The contact pass outside the persistent kernel (the start of a run), a thread per work-list
// entry; the first thread also closes the step's bookkeeping. Compiled for 4 resident blocks per
// SM: 128 registers. Budgets of 80 and 64 registers (6 and 8 blocks) spill the contact law.
__global__ void __launch_bounds__(kThreads, 4)
    k_pair(ParticleView particles, NeighborView lists, const RunParams* runs, double dt, Control control, double limit2,
           bool step_done, ContactWork work) {
    const int u = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    if (u < *work.size) contact_entry(particles, lists, runs, work.cell[u], dt);
    if (first_thread_of_grid()) close_step_words(control, limit2, step_done);
}

__global__ void k_finish(ParticleView particles, NeighborView lists, const RunParams* runs, double dt, bool kick) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < particles.n) finish_step(particles, lists, runs, i, dt, kick);
}

__global__ void k_set_chunk_end(Control control, long long steps) {
    control.chunk_end_step() = control.steps_done() + static_cast<unsigned long long>(steps);
}

__device__ double read_displacement_word(const unsigned long long* word) {
    return __longlong_as_double(static_cast<long long>(*reinterpret_cast<const volatile unsigned long long*>(word)));
}

// The contact pass over the work list: every warp takes one chunk of 32 entries (warp-major over
// the blocks, like the particle pass, so that every SM gets a share), and a list longer than that
// first round (a batch) is handed out in further chunks from a counter as warps get free, so that
// the pass does not wait on the warps that drew the expensive entries. One run's list (57k entries
// for 10k rods) fits in the first round: no atomics at all. Who computes an entry never changes
// its result.
constexpr int kWorkChunk = 32;

__device__ void persistent_contact_pass(const ParticleView& particles, const NeighborView& lists, const RunParams* runs,
                                        double dt, const ContactWork& work, long long cells,
                                        unsigned long long* handed_out) {
    const unsigned int lane = threadIdx.x & 31;
    const long long first_round = static_cast<long long>(gridDim.x) * (blockDim.x / 32) * kWorkChunk;
    long long base = (static_cast<long long>(threadIdx.x / 32) * gridDim.x + blockIdx.x) * kWorkChunk;
    for (;;) {  // warp-uniform: every lane has the same base
        if (base >= cells) return;
        const long long u = base + lane;
        if (u < cells) contact_entry(particles, lists, runs, work.cell[u], dt);
        if (cells <= first_round) return;
        unsigned long long taken = 0;
        if (lane == 0) taken = atomicAdd(handed_out, static_cast<unsigned long long>(kWorkChunk));
        base = first_round + static_cast<long long>(__shfl_sync(0xffffffffu, taken, 0));
    }
}

// A thread's first particle in the particle pass, warp-major over the blocks: a pass of fewer
// particles than threads puts one warp in each block before a second in any, so that every SM
// gets a share (by grid rank, a 10k run's particles sat on a few SMs).
__device__ long long spread_index() {
    return (static_cast<long long>(threadIdx.x / 32) * gridDim.x + blockIdx.x) * 32 + (threadIdx.x & 31);
}

// Entered with the begin of step steps_done + 1 done (and its rebuild, if any).
__global__ void __launch_bounds__(kPersistentThreads, kPersistentBlocksPerSm)
    k_steps_persistent(ParticleView p, NeighborView nb, const RunParams* runs, double dt, Control c, double limit2,
                       cudaGraphConditionalHandle loop, ContactWork work) {
    cg::grid_group grid = cg::this_grid();
    const long long tid = static_cast<long long>(grid.thread_rank());
    const long long nthreads = static_cast<long long>(grid.size());
    const long long first = spread_index();
    std::int64_t done = static_cast<std::int64_t>(c.steps_done());  // read before thread 0 writes it (after the first barrier)
    const std::int64_t end = static_cast<std::int64_t>(c.chunk_end_step());
    const long long cells = *work.size;  // the lists do not change inside the kernel
    for (;;) {
        persistent_contact_pass(p, nb, runs, dt, work, cells, &c.work_handed_out());
        grid.sync();
        ++done;
        if (tid == 0) {
            // Nobody reads these words until the next barrier: the rebuild before this pass is
            // counted and the words it was decided by are cleared (the kernel's begins use words
            // 5 and 6, so only its first pass can find a rebuild), the step is counted, and the
            // begin word the last decision read is reset for the step after next.
            close_step_words(c, limit2, true);
            c.persistent_displacement2(done & 1) = 0ULL;
            c.work_handed_out() = 0ULL;  // the pass is over; the next starts after the next barrier
        }
        if (done == end) {
            for (long long i = first; i < p.n; i += nthreads) finish_step(p, nb, runs, static_cast<int>(i), dt, true);
            if (tid == 0) cudaGraphSetConditional(loop, 0u);
            return;
        }
        double d2 = 0.0;
        for (long long i = first; i < p.n; i += nthreads) {
            finish_and_begin(p, nb, runs, static_cast<int>(i), dt, done + 1);
            d2 = fmax(d2, p.displacement2[i]);
        }
        unsigned long long* word = &c.persistent_displacement2((done + 1) & 1);
        max_displacement_into(word, d2);
        grid.sync();
        if (read_displacement_word(word) > limit2) {  // the same value for every thread: all leave
            if (tid == 0) c.rebuild_forced() = 1ULL;  // the while loop's rebuild kernels run, then this again
            return;
        }
    }
}

int sm_count(int device) {
    int sms = 0;
    check(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device), "SM count");
    return sms;
}

}  // namespace

void launch_begin(const DeviceState& device, double dt, cudaStream_t stream) {
    k_begin<<<blocks_for(device.n()), kThreads, 0, stream>>>(device.particles(), device.runs(), dt, device.control());
}

// Over the work list its size is only known on the device: the grid covers the whole table, and
// the threads past the list's end return at once.
void launch_forces(const DeviceState& device, double dt, double limit2, bool kick, cudaStream_t stream) {
    const long long cells = static_cast<long long>(device.n()) * contact_columns(device.lists());
    const dim3 blocks(static_cast<unsigned int>((cells + kThreads - 1) / kThreads));
    k_pair<<<blocks, kThreads, 0, stream>>>(device.particles(), device.lists(), device.runs(), dt, device.control(),
                                            limit2, kick, contact_work(device));
    k_finish<<<blocks_for(device.n()), kThreads, 0, stream>>>(device.particles(), device.lists(), device.runs(), dt,
                                                              kick);
}

void launch_set_chunk_end(const DeviceState& device, long long steps, cudaStream_t stream) {
    k_set_chunk_end<<<1, 1, 0, stream>>>(device.control(), steps);
}

// A block for every 128 cells of the contact table, at most what can be resident at once (a
// cooperative launch: all blocks resident, for the grid barriers).
void launch_persistent(const DeviceState& device_state, double dt, double limit2, cudaGraphConditionalHandle loop,
                       int device, cudaStream_t stream) {
    int per_sm = 0;
    check(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, k_steps_persistent, kPersistentThreads, 0), "occupancy");
    const long long resident = static_cast<long long>(per_sm) * sm_count(device);
    const long long work = static_cast<long long>(device_state.n()) * contact_columns(device_state.lists());
    const int blocks = static_cast<int>(
        std::max<long long>(1, std::min<long long>(resident, (work + kPersistentThreads - 1) / kPersistentThreads)));
    cudaLaunchConfig_t cfg = {};
    cfg.gridDim = dim3(blocks);
    cfg.blockDim = dim3(kPersistentThreads);
    cfg.stream = stream;
    cudaLaunchAttribute attr[1];
    attr[0].id = cudaLaunchAttributeCooperative;
    attr[0].val.cooperative = 1;
    cfg.attrs = attr;
    cfg.numAttrs = 1;
    check(cudaLaunchKernelEx(&cfg, k_steps_persistent, device_state.particles(), device_state.lists(),
                             device_state.runs(), dt, device_state.control(), limit2, loop, contact_work(device_state)),
          "persistent kernel");
}

bool supports_cooperative_launch(int device) {
    int coop = 0;
    return cudaDeviceGetAttribute(&coop, cudaDevAttrCooperativeLaunch, device) == cudaSuccess && coop != 0;
}

}  // namespace silo::cuda
