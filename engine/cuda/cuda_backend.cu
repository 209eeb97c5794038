// CUDA backend: one thread per particle running the same step kernels as the CPU backend
// (engine/core/step_kernels.hpp, neighbor_kernels.hpp). The whole time step stays on the device:
// the neighbour-list rebuild is decided on the device (the largest end displacement, reduced with
// an integer atomicMax on the bit pattern of a non-negative double, exact and order-free), and
// chunks of steps are replayed as one CUDA graph. No floating-point atomics: every force sum is a
// per-particle loop in fixed order, so runs are bit-reproducible.
#include <cooperative_groups.h>
#include <cuda_runtime.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <map>
#include <memory>
#include <string>

#include "engine/core/backend.hpp"
#include "engine/core/contact_collection.hpp"
#include "engine/core/neighbor_kernels.hpp"
#include "engine/core/one_pass_step.hpp"
#include "engine/core/step_kernels.hpp"
#include "engine/cuda/device_buffer.cuh"
#include "engine/cuda/grid_barrier.cuh"

namespace silo {
namespace cuda {
namespace {

constexpr int kThreads = 128;
// The persistent kernel's blocks: 4 of 128 threads per SM (128 registers a thread). The same
// threads in fewer, larger blocks make a grid barrier cheaper (fewer blocks to gather); the
// figures of each shape are in docs/decisions/cuda-step-scheme.md.
constexpr int kPersistentThreads = 128;
constexpr int kPersistentBlocksPerSm = 4;
constexpr int kScanThreads = 1024;
constexpr int kStepsPerGraph = 100;
namespace cg = cooperative_groups;

// control[0]: largest squared end displacement this step (double bits)
// control[1]: rebuild forced (start, resume, capacity change)
// control[2]: neighbour-list rebuilds done
// control[3]: steps completed
// control[4]: blocks of k_begin finished this step (last-block detection)
// control[5], [6]: persistent kernel: largest squared end displacement of the begins of even and
//                  odd steps (double-buffered: one is reset while the next begin fills the other)
// control[7]: persistent kernel: the step count at which the current chunk ends
// control[8]: persistent kernel: work-list cells handed out beyond the first round of this contact
//             pass (0 between passes)
// control[9..11]: one-pass kernel: largest squared end displacement of the begin of step s in
//             word 9 + s mod 3 (one barrier a step: a word is cleared one step before its reuse)
struct Control {
    unsigned long long* word;
    int* overflow;
};

__device__ bool rebuild_needed(const Control c, double limit2) {
    return c.word[1] != 0ULL || __longlong_as_double(static_cast<long long>(c.word[0])) > limit2;
}

int blocks_for(int n) { return (n + kThreads - 1) / kThreads; }

// The warp's largest squared displacement d2 into `word` (the bits of a non-negative double order
// like the double: an integer atomicMax, exact and order-free).
__device__ void max_displacement_into(unsigned long long* word, double d2) {
    for (int off = 16; off > 0; off >>= 1) d2 = fmax(d2, __shfl_down_sync(0xffffffffu, d2, off));
    if ((threadIdx.x & 31) == 0 && d2 > 0.0) atomicMax(word, static_cast<unsigned long long>(__double_as_longlong(d2)));
}

// The largest end displacement of the block's particles goes into control word 0. In a graph,
// the last block to finish then decides whether the rebuild branch (a conditional node) runs
// next, so a step without rebuild costs no rebuild launches at all.
__device__ void reduce_displacement_and_decide(double d2, Control c, double limit2,
                                               cudaGraphConditionalHandle branch, int decide) {
    max_displacement_into(&c.word[0], d2);
    if (!decide) return;
    __shared__ bool last;
    __syncthreads();
    if (threadIdx.x == 0) {
        __threadfence();
        last = atomicAdd(&c.word[4], 1ULL) == gridDim.x - 1;
    }
    __syncthreads();
    if (last && threadIdx.x == 0) {
        __threadfence();
        const double worst = __longlong_as_double(static_cast<long long>(atomicOr(&c.word[0], 0ULL)));
        const bool forced = atomicOr(&c.word[1], 0ULL) != 0ULL;
        cudaGraphSetConditional(branch, (forced || worst > limit2) ? 1u : 0u);
        c.word[4] = 0ULL;
    }
}

__global__ void k_begin(ParticleView p, const RunParams* runs, double dt, Control c,
                        double limit2, cudaGraphConditionalHandle branch, int decide) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    double d2 = 0.0;
    if (i < p.n) {
        begin_step(p, runs, i, dt, static_cast<std::int64_t>(c.word[3]) + 1);
        d2 = p.displacement2[i];
    }
    reduce_displacement_and_decide(d2, c, limit2, branch, decide);
}

// The end of one step and the start of the next in one pass over the particles (both are
// per-particle; only the rebuild decision between them is global, and it comes last).
__global__ void k_finish_begin(ParticleView p, NeighborView nb, const RunParams* runs, double dt,
                               Control c, double limit2, cudaGraphConditionalHandle branch) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    double d2 = 0.0;
    if (i < p.n) {
        finish_and_begin(p, nb, runs, i, dt, static_cast<std::int64_t>(c.word[3]) + 1);
        d2 = p.displacement2[i];
    }
    reduce_displacement_and_decide(d2, c, limit2, branch, 1);
}

__global__ void k_rb_clear(Control c, double limit2, int* cell_count, int ncells) {
    if (!rebuild_needed(c, limit2)) return;
    for (int k = blockIdx.x * blockDim.x + threadIdx.x; k < ncells; k += gridDim.x * blockDim.x)
        cell_count[k] = 0;
}

__global__ void k_rb_count(Control c, double limit2, ParticleView p, const RunParams* runs,
                           CellGridView g, int* cell_count) {
    if (!rebuild_needed(c, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= p.n) return;
    const int cell = cell_of(p, runs, g, i);
    g.particle_cell[i] = cell;
    if (cell >= 0) atomicAdd(&cell_count[cell], 1);
}

// Exclusive scan of `ncells` counts in one block (the grid's cells, the work list's chunks: a
// few thousand to a few hundred thousand, once per rebuild); `cursor` (optional) gets a copy.
__global__ void k_rb_scan(Control c, double limit2, bool always, const int* cell_count, int* cell_start,
                          int* cursor, int ncells) {
    if (!always && !rebuild_needed(c, limit2)) return;
    __shared__ int partial[kScanThreads];
    const int per = (ncells + kScanThreads - 1) / kScanThreads;
    const int lo = threadIdx.x * per;
    const int hi = min(ncells, lo + per);
    int sum = 0;
    for (int k = lo; k < hi; ++k) sum += cell_count[k];
    partial[threadIdx.x] = sum;
    __syncthreads();
    if (threadIdx.x == 0) {
        int run = 0;
        for (int t = 0; t < kScanThreads; ++t) {
            const int v = partial[t];
            partial[t] = run;
            run += v;
        }
        cell_start[ncells] = run;
    }
    __syncthreads();
    int run = partial[threadIdx.x];
    for (int k = lo; k < hi; ++k) {
        cell_start[k] = run;
        if (cursor) cursor[k] = run;
        run += cell_count[k];
    }
}

// Order inside a cell depends on the atomics, but lists are sorted afterwards: the results do not.
__global__ void k_rb_fill(Control c, double limit2, int n, CellGridView g, int* cursor) {
    if (!rebuild_needed(c, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= n) return;
    const int cell = g.particle_cell[i];
    if (cell >= 0) g.cell_particles[atomicAdd(&cursor[cell], 1)] = i;
}

__global__ void k_rb_half(Control c, double limit2, ParticleView p, const RunParams* runs,
                          CellGridView g, NeighborView old, NeighborView nb, double skin) {
    if (!rebuild_needed(c, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < p.n) build_half_list(p, runs, g, old, nb, skin, i);
}

__global__ void k_rb_copy(Control c, double limit2, NeighborView from, NeighborView to) {
    if (!rebuild_needed(c, limit2)) return;
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= from.n) return;
    const int cnt = from.count[i];
    to.count[i] = cnt;
    for (int k = 0; k < cnt; ++k) {
        const int slot = slot_of(from, i, k);
        to.partner[slot] = from.partner[slot];
        to.history[slot] = from.history[slot];
    }
}

__global__ void k_rb_reverse(Control c, double limit2, ParticleView p, const RunParams* runs,
                             CellGridView g, NeighborView nb) {
    if (!rebuild_needed(c, limit2)) return;
    const int j = blockIdx.x * blockDim.x + threadIdx.x;
    if (j < p.n) build_reverse_list(p, runs, g, nb, j);
}

// The step's bookkeeping, by one thread of the pair pass: every reader of the rebuild words (the
// rebuild kernels) ran before it, and the next writers (the next begin) run after it. The step
// counter counts steps whose forces are done; the next begin reads it.
__device__ void close_step_words(Control c, double limit2, bool step_done) {
    if (rebuild_needed(c, limit2)) c.word[2] += 1;
    c.word[0] = 0ULL;
    c.word[1] = 0ULL;
    if (step_done) c.word[3] += 1;
}

// The contact pass is a table of n rows (particles) and kWallSlots + capacity columns: columns
// 0 .. kWallSlots - 1 are particle i's wall slots (their long chains start first instead of
// trailing the pass), column kWallSlots + k its pair slot k (k-major like the layout, so a warp
// works on neighbouring memory and the expensive contact geometry is spread over many threads).
// The pass walks the work list below, or for comparisons (SILO_CUDA_TABLE=1, graph kernels only)
// the whole table, the column taken from blockIdx.y (no division per cell).
__host__ __device__ int contact_columns(const NeighborView& nb) { return kWallSlots + nb.capacity; }

// The table walk's contact cells: every wall slot, and the pair slots k < count[i].
__device__ bool is_contact_cell(const NeighborView& nb, int i, int column) {
    return column < kWallSlots || column - kWallSlots < nb.count[i];
}

// The work list's cells: the wall slots within reach until the next rebuild (wall_slot_listed;
// about one particle in eight of a packing has any) and the pair slots k < count[i].
__device__ bool is_listed_cell(const ParticleView& p, const NeighborView& nb, const RunParams* runs, double margin,
                               int i, int column) {
    return column < kWallSlots ? wall_slot_listed(p, runs, i, column, margin) : column - kWallSlots < nb.count[i];
}

// The work list: the table's cells that may hold a contact (is_listed_cell), in table order, built
// after each rebuild. The contact pass then runs over full warps: a table
// walk leaves about half of each warp idle (lists are shorter than the capacity), and every
// empty column is still visited. Built in chunks of 32 cells (a warp, one column) counted with
// a ballot and placed by a scan: the same list whatever the timing.
__host__ __device__ int work_chunks(const NeighborView& nb, int particle_blocks, int threads) {
    return contact_columns(nb) * particle_blocks * (threads / 32);
}

// The work-list entry of a contact cell: {i, pair slot, partner, i's run}, or {i, -1 - k, -1, i's
// run} for its wall slot k.
__device__ int4 work_entry(const ParticleView& p, const NeighborView& nb, int i, int column) {
    if (column < kWallSlots) return make_int4(i, -1 - column, -1, p.run[i]);
    const int slot = slot_of(nb, i, column - kWallSlots);
    return make_int4(i, slot, nb.partner[slot], p.run[i]);
}

__device__ int work_chunk() {
    return static_cast<int>((blockIdx.y * gridDim.x + blockIdx.x) * (blockDim.x / 32) + threadIdx.x / 32);
}

__global__ void k_work_count(Control c, double limit2, bool always, ParticleView p, NeighborView nb, const RunParams* runs,
                             double margin, int* chunk_count) {
    if (!always && !rebuild_needed(c, limit2)) return;
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    const unsigned int on =
        __ballot_sync(0xffffffffu, i < nb.n && is_listed_cell(p, nb, runs, margin, i, static_cast<int>(blockIdx.y)));
    if ((threadIdx.x & 31) == 0) chunk_count[work_chunk()] = __popc(on);
}

// Also sets the wall slots left out to what they would compute until the next build (drop_wall_slot),
// and for the one-pass kernel (wall_listed not null) which wall slots are listed and the reverse
// entries' copies of the history (column 0).
__global__ void k_work_fill(Control c, double limit2, bool always, ParticleView p, NeighborView nb, const RunParams* runs,
                            double margin, const int* chunk_start, int4* work, std::uint8_t* wall_listed) {
    if (!always && !rebuild_needed(c, limit2)) return;
    const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
    const int column = static_cast<int>(blockIdx.y);
    const bool mine = i < nb.n && is_listed_cell(p, nb, runs, margin, i, column);
    const unsigned int on = __ballot_sync(0xffffffffu, mine);
    const unsigned int lane = threadIdx.x & 31;
    if (mine) {
        work[chunk_start[work_chunk()] + __popc(on & ((1u << lane) - 1u))] = work_entry(p, nb, i, column);
    } else if (i < nb.n && column < kWallSlots) {
        drop_wall_slot(p, i, column);
    }
    if (wall_listed && i < nb.n && column < kWallSlots) {
        wall_listed[i * kWallSlots + column] = mine ? 1 : 0;
        if (column == 0) copy_reverse_history(nb, i);
    }
}

// One entry of the work list: wall slot -1 - slot of particle i (slot < 0) or the pair in slot
// `slot` with its partner and run, read from the list when it was built: the pass starts every
// load of the contact at once instead of after the count, the partner and the run index.
__device__ void contact_entry(const ParticleView& p, const NeighborView& nb, const RunParams* runs, int4 e, double dt) {
    if (e.y < 0) {
        wall_slot_force(p, runs, e.x, -1 - e.y, e.w, dt);
    } else {
        pair_force(p, nb, runs, e.x, e.z, e.y, e.w, dt);
    }
}

// A cell of the table walk (SILO_CUDA_TABLE=1): the entry the work list would hold, if any.
__device__ void contact_cell(const ParticleView& p, const NeighborView& nb, const RunParams* runs, int i,
                             int column, double dt) {
    if (is_contact_cell(nb, i, column)) contact_entry(p, nb, runs, work_entry(p, nb, i, column), dt);
}

// What the contact pass walks: the work list (default) or, for comparisons
// (SILO_CUDA_TABLE=1), the whole table.
struct ContactWork {
    const int4* cell = nullptr;  // work_entry's; nullptr: the whole table
    const int* size = nullptr;   // on the device, set by the last build
};

// The persistent kernel's contact pass over the work list: every warp takes one chunk of 32
// entries (warp-major over the blocks, like the particle pass, so that every SM gets a share), and
// a list longer than that first round (a batch) is handed out in further chunks from a counter as
// warps get free, so that the pass does not wait on the warps that drew the expensive entries.
// One run's list (57k entries for 10k rods) fits in the first round: no atomics at all, where one
// per warp and chunk (some 4,000 on one address) used to be. Who computes an entry never changes
// its result: the same bits. (Fixed shares for the whole list were 2-4 % slower for a batch, and
// a second walk inlined beside this one made the kernel spill; docs/decisions/cuda-step-scheme.md.)
constexpr int kWorkChunk = 32;

__device__ void persistent_contact_pass(const ParticleView& p, const NeighborView& nb, const RunParams* runs, double dt,
                                        const ContactWork& work, long long cells, unsigned long long* handed_out) {
    const unsigned int lane = threadIdx.x & 31;
    const long long first_round = static_cast<long long>(gridDim.x) * (blockDim.x / 32) * kWorkChunk;
    long long base = (static_cast<long long>(threadIdx.x / 32) * gridDim.x + blockIdx.x) * kWorkChunk;
    for (;;) {  // warp-uniform: every lane has the same base
        if (base >= cells) return;
        const long long u = base + lane;
        if (u < cells) contact_entry(p, nb, runs, work.cell[u], dt);
        if (cells <= first_round) return;
        unsigned long long taken = 0;
        if (lane == 0) taken = atomicAdd(handed_out, static_cast<unsigned long long>(kWorkChunk));
        base = first_round + static_cast<long long>(__shfl_sync(0xffffffffu, taken, 0));
    }
}

__device__ bool first_thread_of_grid() {
    return blockIdx.x == 0 && blockIdx.y == 0 && threadIdx.x == 0;
}

// The contact pass of the graph variants, over the work list (a thread per cell) or the table
// (grid: particle blocks x columns); the first thread also closes the step's bookkeeping. The
// contact kernels are compiled for 4 resident blocks per SM: 128 registers. Budgets of 80 and
// 64 registers (6 and 8 blocks) spill the contact law and were slower (docs/decisions/cuda-step-scheme.md).
__global__ void __launch_bounds__(kThreads, 4) k_pair(ParticleView p, NeighborView nb, const RunParams* runs, double dt,
                       Control c, double limit2, bool step_done, ContactWork work) {
    if (work.cell) {
        const int u = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
        if (u < *work.size) contact_entry(p, nb, runs, work.cell[u], dt);
    } else {
        const int i = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
        if (i < p.n) contact_cell(p, nb, runs, i, static_cast<int>(blockIdx.y), dt);
    }
    if (first_thread_of_grid()) close_step_words(c, limit2, step_done);
}

__global__ void k_finish(ParticleView p, NeighborView nb, const RunParams* runs, double dt, bool kick) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < p.n) finish_step(p, nb, runs, i, dt, kick);
}

// The default step (persistent kernel): the steps between two rebuilds in one cooperative
// kernel, phases separated by grid-wide barriers instead of kernel boundaries, and the rebuild
// decision taken by every thread from the same reduced word after a barrier. It leaves only when
// a rebuild is due (the graph's while loop runs the rebuild kernels and enters it again) or the
// chunk is done. Entered with the begin of step word[3] + 1 done (and its rebuild, if any).
__global__ void k_set_chunk_end(Control c, long long steps) { c.word[7] = c.word[3] + static_cast<unsigned long long>(steps); }

__device__ double read_displacement_word(const unsigned long long* w) {
    return __longlong_as_double(static_cast<long long>(*reinterpret_cast<const volatile unsigned long long*>(w)));
}

// Where the persistent kernel's time goes (SILO_CUDA_PHASE_TIMES=1, diagnostics only): thread 0
// stamps the global timer (ns) as it leaves each of the two barriers of step d, at
// phase_ns[2 (d mod kPhaseRing)] and [... + 1]; stores only, nothing on the step's path waits.
constexpr int kPhaseRing = 4096;
__device__ unsigned long long global_ns() {
    unsigned long long t;
    asm volatile("mov.u64 %0, %%globaltimer;" : "=l"(t));
    return t;
}

// A thread's first particle in a persistent kernel's particle pass, warp-major over the blocks: a
// pass of fewer particles than threads puts one warp in each block before a second in any, so
// that every SM gets a share. By grid rank (particles 0..10k on the first 79 of 528 blocks,
// evidently placed several to an SM) the particle pass of a 10k run took 17.5 us instead of 11.3
// (H100).
__device__ long long spread_index() {
    return (static_cast<long long>(threadIdx.x / 32) * gridDim.x + blockIdx.x) * 32 + (threadIdx.x & 31);
}

__global__ void __launch_bounds__(kPersistentThreads, kPersistentBlocksPerSm) k_steps_persistent(ParticleView p, NeighborView nb, const RunParams* runs, double dt, Control c,
                                   double limit2, cudaGraphConditionalHandle loop, ContactWork work,
                                   unsigned long long* phase_ns, GridBarrier tree) {
    cg::grid_group grid = cg::this_grid();
    KernelBarrier barrier(tree);
    const long long tid = static_cast<long long>(grid.thread_rank());
    const long long nthreads = static_cast<long long>(grid.size());
    const long long first = spread_index();
    std::int64_t done = static_cast<std::int64_t>(c.word[3]);  // read before thread 0 writes it (after the first barrier)
    const std::int64_t end = static_cast<std::int64_t>(c.word[7]);
    const long long cells = *work.size;  // the lists do not change inside the kernel
    const bool timed = phase_ns != nullptr && tid == 0;
    for (;;) {
        persistent_contact_pass(p, nb, runs, dt, work, cells, &c.word[8]);
        barrier.sync();
        ++done;
        if (timed) phase_ns[2 * (done % kPhaseRing)] = global_ns();
        if (tid == 0) {
            // Nobody reads these words until the next barrier: the rebuild before this pass is
            // counted and the words it was decided by are cleared (the kernel's begins use words
            // 5 and 6, so only its first pass can find a rebuild), the step is counted, and the
            // begin word the last decision read is reset for the step after next.
            close_step_words(c, limit2, true);
            c.word[5 + (done & 1)] = 0ULL;
            c.word[8] = 0ULL;  // the pass is over; the next starts after the next barrier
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
        unsigned long long* word = &c.word[5 + ((done + 1) & 1)];
        max_displacement_into(word, d2);
        barrier.sync();
        if (timed) phase_ns[2 * (done % kPhaseRing) + 1] = global_ns();
        if (read_displacement_word(word) > limit2) {  // the same value for every thread: all leave
            if (tid == 0) c.word[1] = 1ULL;  // the while loop's rebuild kernels run, then this again
            return;
        }
    }
}

// The one-pass step (SILO_CUDA_ONE_PASS=1, one_pass_step.hpp), a comparison: the steps between
// two rebuilds in one cooperative kernel like k_steps_persistent, but each step one pass over the
// particles (every particle computes all of its contacts, sums, kicks and drifts from the body
// buffer `now` into `next`) and one grid barrier. Entered with the begin of step word[3] + 1 done
// into `a` (and its rebuild, if any), words 9..11 zero; leaves with the current state in `a`.
__global__ void k_clear_one_pass_words(Control c) {
    for (int k = 9; k < 12; ++k) c.word[k] = 0ULL;
}

// Compiled for 3 blocks of 128 per SM (168 registers): a particle's whole step (its contacts
// summed in registers, then the integration) spills 94 bytes at 4 blocks' 128 registers. One run
// has ~2.4 warps per SM anyway.
constexpr int kOnePassBlocksPerSm = 3;

__device__ Vec3 shfl_vec3(Vec3 v, int from) {
    return {__shfl_sync(0xffffffffu, v.x, from), __shfl_sync(0xffffffffu, v.y, from), __shfl_sync(0xffffffffu, v.z, from)};
}

// One particle's step by kLanes lanes of a warp: with 4, lane l of the particle's group computes
// its entries l, l + 4, ... a round at a time (its chain is a quarter as long), and each round's
// four results go in list order to the group's first lane, which sums them as own_contacts does
// (the same bits), adds the walls and integrates. `i` may be past the end (lanes of the warp's
// last particles): every lane must take part in the shuffles.
template <int kLanes>
__device__ double one_pass_particle(const ParticleView& now, const ParticleView& next, const NeighborView& nb,
                                    const RunParams* runs, const std::uint8_t* wall_listed, long long i, double dt,
                                    std::int64_t next_step, bool last) {
    if constexpr (kLanes == 1) {
        return i < now.n ? one_pass_step(now, next, nb, runs, wall_listed, static_cast<int>(i), dt, next_step, last) : 0.0;
    } else {
        const unsigned int lane = threadIdx.x & 31;
        const unsigned int sub = lane % kLanes;
        const int lead = static_cast<int>(lane - sub);
        const bool valid = i < now.n;
        const int p = valid ? static_cast<int>(i) : 0;
        int run = 0, count = 0, entries = 0;
        Vec3 x = zero3();
        if (valid) {
            run = now.run[p];
            x = now.x[p];
            count = nb.count[p];
            entries = count + nb.reverse_count[p];
        }
        int rounds = (entries + kLanes - 1) / kLanes;  // the warp's largest (every build: no sm_80 reduce)
        for (int off = 16; off > 0; off >>= 1) rounds = max(rounds, __shfl_xor_sync(0xffffffffu, rounds, off));
        Vec3 F = zero3(), T = zero3();
        double max_ov = 0.0;
        for (int r = 0; r < rounds; ++r) {
            const int k = kLanes * r + static_cast<int>(sub);
            EntryResult e{zero3(), zero3(), 0.0};
            if (k < entries) e = own_entry(now, nb, runs, p, run, count, k, dt, last);
            for (int u = 0; u < kLanes; ++u) {
                const EntryResult got{shfl_vec3(e.force_on_i, lead + u), shfl_vec3(e.point, lead + u),
                                      __shfl_sync(0xffffffffu, e.overlap, lead + u)};
                if (sub == 0 && kLanes * r + u < entries) add_entry(x, got, F, T, max_ov);
            }
        }
        if (!valid || sub != 0) return 0.0;
        const ForceSum f = total_force(runs[run], F, T, max_ov, own_walls(now, runs, wall_listed, p, run, x, dt, last));
        return one_pass_finish(now, next, runs, p, f, dt, next_step, last);
    }
}

template <int kLanes>
__global__ void __launch_bounds__(kPersistentThreads, kOnePassBlocksPerSm)
    k_steps_one_pass(ParticleView a, ParticleView b, NeighborView nb, const RunParams* runs, const std::uint8_t* wall_listed,
                     double dt, Control c, double limit2, cudaGraphConditionalHandle loop, unsigned long long* phase_ns,
                     GridBarrier tree) {
    cg::grid_group grid = cg::this_grid();
    KernelBarrier barrier(tree);
    const long long tid = static_cast<long long>(grid.thread_rank());
    const long long nthreads = static_cast<long long>(grid.size());
    const long long first = spread_index();
    std::int64_t done = static_cast<std::int64_t>(c.word[3]);  // read before thread 0 writes it (after the first barrier)
    const std::int64_t end = static_cast<std::int64_t>(c.word[7]);
    const bool timed = phase_ns != nullptr && tid == 0;
    bool in_b = false;  // the current body state is in b
    for (;;) {
        const bool last = done + 1 == end;
        const ParticleView& now = in_b ? b : a;
        const ParticleView& next = in_b ? a : b;
        // kLanes lanes a particle; the loop's bound is the warp's first particle (warp-uniform).
        double d2 = 0.0;
        for (long long w = (first & ~31LL) / kLanes; w < a.n; w += nthreads / kLanes)
            d2 = fmax(d2, one_pass_particle<kLanes>(now, next, nb, runs, wall_listed, w + (threadIdx.x & 31) / kLanes, dt,
                                                    done + 2, last));
        unsigned long long* word = &c.word[9 + (done + 2) % 3];
        max_displacement_into(word, d2);
        barrier.sync();
        ++done;
        in_b = !in_b;
        if (timed) phase_ns[2 * (done % kPhaseRing)] = phase_ns[2 * (done % kPhaseRing) + 1] = global_ns();
        if (tid == 0) {
            // The rebuild before this kernel is counted and its words cleared; the word the begin
            // of step done + 3 will fill was last read before this barrier: cleared for it.
            close_step_words(c, limit2, true);
            c.word[9 + (done + 3) % 3] = 0ULL;
        }
        const bool finished = done == end;
        if (finished || read_displacement_word(word) > limit2) {  // the same value for every thread
            if (in_b)
                for (long long i = first; i < a.n; i += nthreads) copy_body(b, a, static_cast<int>(i));
            if (tid == 0) {
                if (finished) {
                    cudaGraphSetConditional(loop, 0u);
                } else {
                    c.word[1] = 1ULL;  // the while loop's rebuild kernels run, then this again
                }
            }
            return;
        }
    }
}

// Whole-system figures in one block: strided per-thread sums, then a fixed tree: deterministic.
struct DeviceDiagnostics {
    double ke_t, ke_r, max_ov, max_ratio, max_z;
    long long active, exited, contacts, finite;
};

// One block per run, over that run's particles [bounds[k], bounds[k + 1]).
__global__ void k_diagnostics(ParticleView p, NeighborView nb, const RunParams* runs,
                              const int* bounds, DeviceDiagnostics* out) {
    __shared__ DeviceDiagnostics sh[256];
    DeviceDiagnostics d{0, 0, 0, 0, -1e300, 0, 0, 0, 1};
    for (int i = bounds[blockIdx.x] + threadIdx.x; i < bounds[blockIdx.x + 1]; i += blockDim.x) {
        if (p.exit_step[i] >= 0) ++d.exited;
        if (!(p.status[i] & kActive)) continue;
        const RunParams& rp = runs[p.run[i]];
        ++d.active;
        d.ke_t += 0.5 * rp.shape.mass * norm2(p.v[i]);
        d.ke_r += rotational_energy(p.axis[i], p.L[i], inertia_of(rp));
        d.max_ov = fmax(d.max_ov, p.max_overlap[i]);
        d.max_ratio = fmax(d.max_ratio, p.max_overlap[i] / (2.0 * rp.shape.radius));
        d.max_z = fmax(d.max_z, p.x[i].z);
        const double s = p.x[i].x + p.x[i].y + p.x[i].z + p.v[i].x + p.v[i].y + p.v[i].z +
                         p.L[i].x + p.L[i].y + p.L[i].z;
        if (!isfinite(s)) d.finite = 0;
        for (int k = 0; k < nb.count[i]; ++k) d.contacts += nb.pair_overlap[slot_of(nb, i, k)] > 0.0;
    }
    sh[threadIdx.x] = d;
    __syncthreads();
    for (int stride = blockDim.x / 2; stride > 0; stride >>= 1) {
        if (threadIdx.x < stride) {
            DeviceDiagnostics& a = sh[threadIdx.x];
            const DeviceDiagnostics& b = sh[threadIdx.x + stride];
            a.ke_t += b.ke_t;
            a.ke_r += b.ke_r;
            a.max_ov = fmax(a.max_ov, b.max_ov);
            a.max_ratio = fmax(a.max_ratio, b.max_ratio);
            a.max_z = fmax(a.max_z, b.max_z);
            a.active += b.active;
            a.exited += b.exited;
            a.contacts += b.contacts;
            a.finite = a.finite && b.finite;
        }
        __syncthreads();
    }
    if (threadIdx.x == 0) out[blockIdx.x] = sh[0];
}

class CudaBackend final : public Backend {
public:
    explicit CudaBackend(int device) : device_(device) {
        check(cudaSetDevice(device_), "cudaSetDevice");
        check(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking), "cudaStreamCreate");
        check(cudaStreamCreateWithFlags(&side_, cudaStreamNonBlocking), "cudaStreamCreate");
        // The default is the persistent kernel over the work list (the fastest, docs/decisions/cuda-step-scheme.md);
        // the others are kept for comparisons: SILO_CUDA_CONDITIONAL_GRAPH=1 (graph kernels per
        // step, the rebuild a conditional node), SILO_CUDA_TABLE=1 (graph kernels whose contact
        // pass walks the whole table instead of the work list), SILO_CUDA_UNFUSED=1 (begin and
        // finish apart), SILO_CUDA_PLAIN_GRAPH=1 (every rebuild kernel launched each step,
        // returning early); SILO_CUDA_TREE_BARRIER=1 gives the persistent kernel the two-level
        // grid barrier of grid_barrier.cuh instead of cooperative_groups' grid.sync();
        // SILO_CUDA_ONE_PASS=1 runs the one-pass step (k_steps_one_pass) instead of the two passes.
        use_conditional_ = std::getenv("SILO_CUDA_PLAIN_GRAPH") == nullptr;
        fuse_ = std::getenv("SILO_CUDA_UNFUSED") == nullptr;
        use_work_list_ = std::getenv("SILO_CUDA_TABLE") == nullptr;
        persistent_ = use_conditional_ && fuse_ && use_work_list_ && std::getenv("SILO_CUDA_CONDITIONAL_GRAPH") == nullptr;
        one_pass_ = persistent_ && std::getenv("SILO_CUDA_ONE_PASS") != nullptr;
        if (one_pass_) one_pass_lanes_ = std::atoi(std::getenv("SILO_CUDA_ONE_PASS")) == 4 ? 4 : 1;
        control_.resize(12);
        overflow_.resize(1);
        if (persistent_ && std::getenv("SILO_CUDA_TREE_BARRIER")) {  // also for the one-pass kernel
            tree_barrier_.resize(kBarrierWords);
            tree_barrier_.zero();
        }
        if (persistent_ && std::getenv("SILO_CUDA_PHASE_TIMES")) {
            phase_ns_.resize(2 * kPhaseRing);
            phase_ns_.zero();
        }
    }
    ~CudaBackend() override {
        report_phase_times();
        for (auto& [key, exec] : graphs_) cudaGraphExecDestroy(exec);
        cudaStreamDestroy(stream_);
        cudaStreamDestroy(side_);
    }

    std::string name() const override { return "cuda"; }

    void upload(const SimState& s) override {
        meta_ = s;  // keeps the scalars; the arrays are replaced by the device copies below
        n_ = s.size();
        runs_.upload(s.runs);
        bounds_.upload(run_boundaries(s));
        diag_.resize(s.runs.size());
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
        setup_grid(s);
        if (one_pass_) {
            wall_listed_.resize(static_cast<std::size_t>(n_) * kWallSlots);
            wall_listed_.zero();
            sync_second_buffer();
        }
        // A generous capacity avoids regrowing; the CPU's is a lower bound for these particles.
        int capacity = std::max(s.capacity, 24);
        allocate_lists(capacity);
        if (s.capacity > 0 && !s.count.empty()) upload_lists(s);
        launch_work_list(stream_, true);  // lists not built by the rebuild kernels
        std::vector<unsigned long long> ctl = {0ULL, s.capacity > 0 ? 0ULL : 1ULL,
                                               static_cast<unsigned long long>(s.rebuilds),
                                               static_cast<unsigned long long>(s.step), 0ULL, 0ULL, 0ULL, 0ULL, 0ULL,
                                               0ULL, 0ULL, 0ULL};
        control_.upload(ctl);
        forces_valid_ = s.forces_valid;
        check(cudaDeviceSynchronize(), "upload");
    }

    void download(SimState& s) override {
        check(cudaStreamSynchronize(stream_), "sync");
        s = meta_;
        x_.download(s.x); v_.download(s.v); L_.download(s.L); F_.download(s.F); T_.download(s.T);
        axis_.download(s.axis); omega_.download(s.omega); exit_velocity_.download(s.exit_velocity);
        ref0_.download(s.ref_end0); ref1_.download(s.ref_end1); q_.download(s.q); run_.download(s.run);
        status_.download(s.status); exit_step_.download(s.exit_step); wall_history_.download(s.wall_history);
        download_lists(s);
        std::vector<unsigned long long> ctl;
        control_.download(ctl);
        s.rebuilds = static_cast<std::int64_t>(ctl[2]);
        s.step = static_cast<std::int64_t>(ctl[3]);
        s.forces_valid = forces_valid_;
    }

    void advance(std::int64_t steps) override {
        for (;;) {
            save_for_retry();
            run_steps(steps);
            int overflow = 0;
            check(cudaMemcpyAsync(&overflow, overflow_.data(), sizeof(int), cudaMemcpyDeviceToHost, stream_), "overflow");
            check(cudaStreamSynchronize(stream_), "advance");
            if (!overflow) return;
            // A list did not fit: restore the chunk's start, grow, and run the chunk again. The
            // results are those of a run that had the larger capacity from the start.
            restore_after_overflow(capacity_ + capacity_ / 2);
        }
    }

    std::vector<Diagnostics> run_diagnostics() override {
        const int nruns = static_cast<int>(meta_.runs.size());
        k_diagnostics<<<nruns, 256, 0, stream_>>>(pview(), nview(), runs_.data(), bounds_.data(), diag_.data());
        check(cudaGetLastError(), "k_diagnostics");
        std::vector<DeviceDiagnostics> d;
        check(cudaStreamSynchronize(stream_), "diagnostics");
        diag_.download(d);
        std::vector<unsigned long long> ctl;
        control_.download(ctl);
        std::vector<Diagnostics> out(nruns);
        for (int k = 0; k < nruns; ++k) {
            Diagnostics& o = out[k];
            o.kinetic_translational = d[k].ke_t;
            o.kinetic_rotational = d[k].ke_r;
            o.max_overlap = d[k].max_ov;
            o.max_overlap_ratio = d[k].max_ratio;
            o.max_height = d[k].max_z;
            o.active = d[k].active;
            o.exited = d[k].exited;
            o.pair_contacts = d[k].contacts;
            o.finite = d[k].finite != 0;
            o.rebuilds = static_cast<std::int64_t>(ctl[2]);
        }
        return out;
    }

    void exits(std::vector<std::int64_t>& exit_step, std::vector<Vec3>& velocity) override {
        check(cudaStreamSynchronize(stream_), "sync");
        exit_step_.download(exit_step);
        exit_velocity_.download(velocity);
    }

    std::vector<ContactRecord> contacts() override {
        check(cudaStreamSynchronize(stream_), "sync");
        std::vector<int> count, partner;
        std::vector<double> ov;
        std::vector<Vec3> pp, pf;
        std::vector<double> wov;
        std::vector<Vec3> wp, wf;
        count_.download(count); wall_overlap_.download(wov); wall_point_.download(wp); wall_force_.download(wf);
        partner = to_particle_major(partner_);
        ov = to_particle_major(pov_);
        pp = to_particle_major(pp_);
        pf = to_particle_major(pf_);
        return collect_contacts(n_, capacity_, count, partner, ov, pp, pf, wov, wp, wf);
    }

private:
    // The host keeps a particle's slots together (slot i * capacity + k), the device slot k of
    // all particles together (slot i + k * n).
    template <class T>
    std::vector<T> to_particle_major(const DeviceBuffer<T>& d) const {
        std::vector<T> dev, host(static_cast<std::size_t>(n_) * capacity_);
        d.download(dev);
        for (int i = 0; i < n_; ++i)
            for (int k = 0; k < capacity_; ++k) host[i * capacity_ + k] = dev[i + static_cast<std::size_t>(k) * n_];
        return host;
    }

    void upload_lists(const SimState& s) {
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

    void download_lists(SimState& s) const {
        s.capacity = capacity_;
        count_.download(s.count);
        rev_count_.download(s.reverse_count);
        s.partner = to_particle_major(partner_);
        s.history = to_particle_major(history_);
        s.reverse_slot = to_particle_major(rev_slot_);
        for (int& slot : s.reverse_slot) slot = (slot % n_) * capacity_ + slot / n_;
    }

    double limit2() const { return rebuild_limit2(meta_.skin); }

    void setup_grid(const SimState& s) {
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
        for (const RunParams& r : s.runs) {  // every silo's full cross-section and the exit zone
            lo = {std::min(lo.x, r.grid_offset.x - rmax - range), std::min(lo.y, r.grid_offset.y - rmax - range),
                  std::min(lo.z, -2.0 * range)};
            hi = {std::max(hi.x, r.grid_offset.x + rmax + range), std::max(hi.y, r.grid_offset.y + rmax + range),
                  std::max(hi.z, range)};
        }
        hi.z += range;  // one layer above the highest particle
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
        drop_graphs();
    }

    void allocate_lists(int capacity) {
        capacity_ = capacity;
        const std::size_t slots = static_cast<std::size_t>(n_) * capacity_;
        for (auto* b : {&count_, &rev_count_, &alt_count_}) { b->resize(n_); b->zero(); }
        for (auto* b : {&partner_, &rev_slot_, &alt_partner_}) { b->resize(slots); b->zero(); }
        for (auto* b : {&history_, &alt_history_, &pf_, &pp_}) { b->resize(slots); b->zero(); }
        pov_.resize(slots); pov_.zero();
        if (one_pass_) { rev_history_.resize(slots); rev_history_.zero(); }
        const NeighborView nb = nview();
        work_.resize(static_cast<std::size_t>(n_) * contact_columns(nb));
        work_chunk_count_.resize(work_list_chunks());
        work_chunk_start_.resize(work_list_chunks() + 1);
        drop_graphs();
    }

    ParticleView pview() const {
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

    NeighborView nview() const {
        NeighborView nb;
        nb.n = n_;
        nb.capacity = capacity_;
        nb.stride_i = 1;
        nb.stride_k = n_;
        nb.count = count_.data(); nb.partner = partner_.data(); nb.history = history_.data();
        nb.pair_force = pf_.data(); nb.pair_point = pp_.data(); nb.pair_overlap = pov_.data();
        nb.reverse_count = rev_count_.data(); nb.reverse_slot = rev_slot_.data();
        nb.reverse_history = rev_history_.data();  // one-pass kernel only (else null)
        nb.overflow = overflow_.data();
        return nb;
    }

    // The one-pass kernel's second buffer of the body state neighbours read (one_pass_step.hpp).
    ParticleView pview_second() const {
        ParticleView p = pview();
        p.x = x2_.data(); p.axis = axis2_.data(); p.v = v2_.data(); p.omega = omega2_.data(); p.status = status2_.data();
        return p;
    }

    // The second buffer equal to the first (after an upload or a restore): a particle inactive in
    // both then has the same state in both, which the one-pass step relies on.
    void sync_second_buffer() {
        x2_.copy_from(x_, stream_); axis2_.copy_from(axis_, stream_); v2_.copy_from(v_, stream_);
        omega2_.copy_from(omega_, stream_); status2_.copy_from(status_, stream_);
    }

    NeighborView alt_view() const {
        NeighborView nb = nview();
        nb.count = alt_count_.data(); nb.partner = alt_partner_.data(); nb.history = alt_history_.data();
        return nb;
    }

    Control control() const { return {control_.data(), overflow_.data()}; }

    // The rebuild kernels: each returns at once unless the device decided to rebuild.
    void launch_rebuild(cudaStream_t st) {
        const int b = blocks_for(n_);
        const Control c = control();
        const double l2 = limit2();
        const ParticleView p = pview();
        const NeighborView nb = nview();
        const RunParams* runs = runs_.data();
        k_rb_clear<<<std::max(1, std::min(1024, (ncells_ + kThreads - 1) / kThreads)), kThreads, 0, st>>>(c, l2, cell_count_.data(), ncells_);
        k_rb_count<<<b, kThreads, 0, st>>>(c, l2, p, runs, grid_, cell_count_.data());
        k_rb_scan<<<1, kScanThreads, 0, st>>>(c, l2, false, cell_count_.data(), cell_start_.data(), cell_cursor_.data(), ncells_);
        k_rb_fill<<<b, kThreads, 0, st>>>(c, l2, n_, grid_, cell_cursor_.data());
        k_rb_half<<<b, kThreads, 0, st>>>(c, l2, p, runs, grid_, nb, alt_view(), meta_.skin);
        k_rb_copy<<<b, kThreads, 0, st>>>(c, l2, alt_view(), nb);
        k_rb_reverse<<<b, kThreads, 0, st>>>(c, l2, p, runs, grid_, nb);
        launch_work_list(st, false);
    }

    // Builds the work list of the current lists on `st`: always, or only where a rebuild is due.
    void launch_work_list(cudaStream_t st, bool always) {
        if (!use_work_list_) return;
        const NeighborView nb = nview();
        const dim3 table(blocks_for(n_), contact_columns(nb));
        const int chunks = work_list_chunks();
        const ParticleView p = pview();
        const double margin = wall_list_margin(meta_.skin);
        k_work_count<<<table, kThreads, 0, st>>>(control(), limit2(), always, p, nb, runs_.data(), margin,
                                                 work_chunk_count_.data());
        k_rb_scan<<<1, kScanThreads, 0, st>>>(control(), limit2(), always, work_chunk_count_.data(), work_chunk_start_.data(),
                                              nullptr, chunks);
        k_work_fill<<<table, kThreads, 0, st>>>(control(), limit2(), always, p, nb, runs_.data(), margin,
                                                work_chunk_start_.data(), work_.data(), wall_listed_.data());
        check(cudaGetLastError(), "work list");
    }

    ContactWork contact_work() const {
        if (!use_work_list_) return {};
        return {work_.data(), work_chunk_start_.data() + work_list_chunks()};
    }

    // Warp-sized chunks of the table that the work list is built from (k_work_count's grid).
    int work_list_chunks() const { return work_chunks(nview(), blocks_for(n_), kThreads); }

    // The contact pass. Over the work list its size is only known on the device: the grid covers
    // the whole table, and the threads past the list's end return at once.
    void launch_pair(bool kick) {
        const long long cells = static_cast<long long>(n_) * contact_columns(nview());
        const dim3 blocks = use_work_list_ ? dim3(static_cast<unsigned int>((cells + kThreads - 1) / kThreads))
                                           : dim3(blocks_for(n_), contact_columns(nview()));
        k_pair<<<blocks, kThreads, 0, stream_>>>(pview(), nview(), runs_.data(), meta_.dt, control(), limit2(), kick,
                                                 contact_work());
    }

    void launch_forces(bool kick) {
        launch_pair(kick);
        k_finish<<<blocks_for(n_), kThreads, 0, stream_>>>(pview(), nview(), runs_.data(), meta_.dt, kick);
    }

    void launch_rebuild_and_forces(bool kick) {
        launch_rebuild(stream_);
        launch_forces(kick);
    }

    void launch_step() {
        k_begin<<<blocks_for(n_), kThreads, 0, stream_>>>(pview(), runs_.data(), meta_.dt, control(), limit2(), 0, 0);
        launch_rebuild_and_forces(true);
    }

    // A conditional handle of the graph being captured on stream_ (reset to `initial` at each
    // launch of the graph).
    cudaGraphConditionalHandle new_branch(unsigned int initial = 0) {
        cudaStreamCaptureStatus status;
        cudaGraph_t graph;
        check(cudaStreamGetCaptureInfo(stream_, &status, nullptr, &graph, nullptr, nullptr, nullptr), "capture info");
        cudaGraphConditionalHandle branch;
        check(cudaGraphConditionalHandleCreate(&branch, graph, initial, cudaGraphCondAssignDefault), "conditional handle");
        return branch;
    }

    // Appends to the capture on stream_ a conditional node (if or while, on `handle`) whose
    // body is what `launch_body(side_)` launches, captured on the side stream.
    template <class LaunchBody>
    void add_conditional_node(cudaGraphConditionalHandle handle, cudaGraphConditionalNodeType type,
                              LaunchBody&& launch_body) {
        cudaStreamCaptureStatus status;
        cudaGraph_t graph;
        const cudaGraphNode_t* deps = nullptr;
        size_t ndeps = 0;
        check(cudaStreamGetCaptureInfo(stream_, &status, nullptr, &graph, &deps, nullptr, &ndeps), "capture info");
        cudaGraphNodeParams cp = {};
        cp.type = cudaGraphNodeTypeConditional;
        cp.conditional.handle = handle;
        cp.conditional.type = type;
        cp.conditional.size = 1;
        cudaGraphNode_t node;
        check(cudaGraphAddNode(&node, graph, deps, nullptr, ndeps, &cp), "conditional node");
        cudaGraph_t body = cp.conditional.phGraph_out[0];
        check(cudaStreamBeginCaptureToGraph(side_, body, nullptr, nullptr, 0, cudaStreamCaptureModeRelaxed), "body capture");
        launch_body(side_);
        check(cudaStreamEndCapture(side_, &body), "body capture end");
        check(cudaStreamUpdateCaptureDependencies(stream_, &node, nullptr, 1, cudaStreamSetCaptureDependencies), "capture deps");
    }

    // `steps` steps with the rebuild as a conditional node (CUDA 12.4+ graphs) and the end of
    // each step fused with the start of the next: per step one pair kernel and one particle
    // kernel, plus the rebuild branch when it is taken.
    void capture_steps_conditional(int steps) {
        cudaGraphConditionalHandle branch = new_branch();
        k_begin<<<blocks_for(n_), kThreads, 0, stream_>>>(pview(), runs_.data(), meta_.dt, control(), limit2(), branch, 1);
        for (int k = 0; k < steps; ++k) {
            add_conditional_node(branch, cudaGraphCondTypeIf, [this](cudaStream_t st) { launch_rebuild(st); });
            launch_pair(true);
            if (k + 1 == steps || !fuse_) {
                k_finish<<<blocks_for(n_), kThreads, 0, stream_>>>(pview(), nview(), runs_.data(), meta_.dt, true);
                if (k + 1 < steps) {  // unfused, for comparisons: begin as its own kernel
                    branch = new_branch();
                    k_begin<<<blocks_for(n_), kThreads, 0, stream_>>>(pview(), runs_.data(), meta_.dt, control(), limit2(), branch, 1);
                }
            } else {
                branch = new_branch();
                k_finish_begin<<<blocks_for(n_), kThreads, 0, stream_>>>(pview(), nview(), runs_.data(), meta_.dt,
                                                                          control(), limit2(), branch);
            }
        }
    }

    // `steps` steps as: set the chunk's end, begin the first step, then while (chunk not done)
    // { rebuild kernels (returning at once unless due), persistent kernel }.
    void capture_steps_persistent(int steps) {
        const Control c = control();
        const double l2 = limit2();
        k_set_chunk_end<<<1, 1, 0, stream_>>>(c, steps);
        k_begin<<<blocks_for(n_), kThreads, 0, stream_>>>(pview(), runs_.data(), meta_.dt, c, l2, 0, 0);
        const cudaGraphConditionalHandle loop = new_branch(1);
        add_conditional_node(loop, cudaGraphCondTypeWhile, [&](cudaStream_t st) {
            launch_rebuild(st);
            if (one_pass_) {
                k_clear_one_pass_words<<<1, 1, 0, st>>>(c);
                launch_one_pass(st, loop);
            } else {
                launch_persistent(st, loop);
            }
        });
    }

    // The one-pass kernel (SILO_CUDA_ONE_PASS=1: a lane a particle; =4: four lanes a particle):
    // at least one block per SM (its particles spread warp-major over them), at most what fits.
    void launch_one_pass(cudaStream_t st, cudaGraphConditionalHandle loop) {
        if (one_pass_lanes_ == 4) {
            launch_one_pass_kernel(k_steps_one_pass<4>, 4, st, loop);
        } else {
            launch_one_pass_kernel(k_steps_one_pass<1>, 1, st, loop);
        }
    }

    template <class Kernel>
    void launch_one_pass_kernel(Kernel kernel, int lanes, cudaStream_t st, cudaGraphConditionalHandle loop) {
        const long long threads = static_cast<long long>(n_) * lanes;
        const int blocks = static_cast<int>(std::min<long long>(
            resident_blocks(kernel), std::max<long long>(sm_count(), (threads + kPersistentThreads - 1) / kPersistentThreads)));
        launch_cooperative(kernel, blocks, st, "one-pass kernel", pview(), pview_second(), nview(), runs_.data(),
                           static_cast<const std::uint8_t*>(wall_listed_.data()), meta_.dt, control(), limit2(), loop,
                           phase_ns_.size() ? phase_ns_.data() : nullptr, tree_barrier());
    }

    // The persistent kernel: a block for every 128 cells of the contact table, at most what fits.
    void launch_persistent(cudaStream_t st, cudaGraphConditionalHandle loop) {
        const long long work = static_cast<long long>(n_) * contact_columns(nview());
        const int blocks = static_cast<int>(std::max<long long>(
            1, std::min<long long>(resident_blocks(k_steps_persistent), (work + kPersistentThreads - 1) / kPersistentThreads)));
        launch_cooperative(k_steps_persistent, blocks, st, "persistent kernel", pview(), nview(), runs_.data(), meta_.dt,
                           control(), limit2(), loop, contact_work(), phase_ns_.size() ? phase_ns_.data() : nullptr,
                           tree_barrier());
    }

    int sm_count() const {
        int sms = 0;
        check(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device_), "SM count");
        return sms;
    }

    // How many blocks of kPersistentThreads of `kernel` can be resident at once on the card.
    template <class Kernel>
    long long resident_blocks(Kernel kernel) const {
        int per_sm = 0;
        check(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, kernel, kPersistentThreads, 0), "occupancy");
        return static_cast<long long>(per_sm) * sm_count();
    }

    GridBarrier tree_barrier() const { return GridBarrier{tree_barrier_.size() ? tree_barrier_.data() : nullptr}; }

    // A cooperative launch (all blocks resident: grid barriers) of blocks x kPersistentThreads on `st`.
    template <class Kernel, class... Args>
    void launch_cooperative(Kernel kernel, int blocks, cudaStream_t st, const char* what, Args... args) {
        cudaLaunchConfig_t cfg = {};
        cfg.gridDim = dim3(blocks);
        cfg.blockDim = dim3(kPersistentThreads);
        cfg.stream = st;
        cudaLaunchAttribute attr[1];
        attr[0].id = cudaLaunchAttributeCooperative;
        attr[0].val.cooperative = 1;
        cfg.attrs = attr;
        cfg.numAttrs = 1;
        check(cudaLaunchKernelEx(&cfg, kernel, args...), what);
    }

    // SILO_CUDA_PHASE_TIMES=1: the persistent kernel's phases, medians over the last steps of
    // this backend (the ring of stamps), on stderr (bench_gpu). The contact pass of step d runs
    // from the particle barrier of d - 1 to its own barrier; steps with a rebuild or a kernel
    // entry between them are not consecutive stamps and fall out of the median's middle.
    void report_phase_times() const noexcept {
        if (!phase_ns_.size()) return;
        std::vector<unsigned long long> t;
        try {
            phase_ns_.download(t);
        } catch (...) {
            return;
        }
        std::vector<double> contact, particle;
        for (int d = 0; d < kPhaseRing; ++d) {
            const int prev = (d + kPhaseRing - 1) % kPhaseRing;
            const unsigned long long a = t[2 * d], b = t[2 * d + 1], b_prev = t[2 * prev + 1];
            if (a == 0 || b < a) continue;
            particle.push_back(1e-3 * static_cast<double>(b - a));
            if (b_prev != 0 && a > b_prev) contact.push_back(1e-3 * static_cast<double>(a - b_prev));
        }
        const auto median = [](std::vector<double> v) {
            if (v.empty()) return 0.0;
            std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
            return v[v.size() / 2];
        };
        std::fprintf(stderr, "cuda phase times (median of %zu steps, %d particles): contact pass + barrier %.2f us, particle pass + barrier %.2f us\n",
                     particle.size(), n_, median(contact), median(particle));
    }

    cudaGraphExec_t graph_of_steps(int steps) {
        auto it = graphs_.find(steps);
        if (it != graphs_.end()) return it->second;
        cudaGraph_t g;
        cudaGraphExec_t exec;
        if (use_conditional_) {
            try {
                check(cudaStreamBeginCapture(stream_, cudaStreamCaptureModeRelaxed), "capture");
                if (persistent_) {
                    capture_steps_persistent(steps);
                } else {
                    capture_steps_conditional(steps);
                }
                check(cudaStreamEndCapture(stream_, &g), "end capture");
                check(cudaGraphInstantiate(&exec, g, 0), "instantiate");
                cudaGraphDestroy(g);
                graphs_[steps] = exec;
                return exec;
            } catch (const std::exception& e) {
                // Older driver: fall back to rebuild kernels that return early (said once: a
                // benchmark must not measure the fallback unawares).
                cudaStreamEndCapture(stream_, &g);
                cudaGetLastError();
                use_conditional_ = false;
                std::fprintf(stderr, "silo: CUDA graph with conditional nodes%s not available (%s): plain graph\n",
                             persistent_ ? " and a persistent kernel" : "", e.what());
            }
        }
        check(cudaStreamBeginCapture(stream_, cudaStreamCaptureModeRelaxed), "capture");
        for (int k = 0; k < steps; ++k) launch_step();
        check(cudaStreamEndCapture(stream_, &g), "end capture");
        check(cudaGraphInstantiate(&exec, g, 0), "instantiate");
        cudaGraphDestroy(g);
        graphs_[steps] = exec;
        return exec;
    }

    void drop_graphs() {
        for (auto& [k, exec] : graphs_) cudaGraphExecDestroy(exec);
        graphs_.clear();
    }

    // Every evaluation stores its contact points (the gather's torques come from them): a step
    // whose contacts are recorded runs like any other.
    void run_steps(std::int64_t steps) {
        if (!forces_valid_) {
            launch_rebuild_and_forces(false);
            forces_valid_ = true;
        }
        std::int64_t left = steps;
        const cudaGraphExec_t chunk = left >= kStepsPerGraph ? graph_of_steps(kStepsPerGraph) : nullptr;
        while (left >= kStepsPerGraph) {
            check(cudaGraphLaunch(chunk, stream_), "graph launch");
            left -= kStepsPerGraph;
        }
        if (left > 0) check(cudaGraphLaunch(graph_of_steps(static_cast<int>(left)), stream_), "graph launch");
        check(cudaGetLastError(), "step kernels");
    }

    // Device-side copy of everything a chunk changes, to redo it after a list overflow.
    struct Saved {
        DeviceBuffer<Vec3> x, v, L, F, T, axis, omega, ev, r0, r1, wh, hist;
        DeviceBuffer<Quat> q;
        DeviceBuffer<std::uint8_t> status;
        DeviceBuffer<std::int64_t> es;
        DeviceBuffer<int> count, partner, rc, rs;
        DeviceBuffer<unsigned long long> control;
        bool forces_valid;
    };

    void save_for_retry() {
        if (!saved_) saved_ = std::make_unique<Saved>();
        Saved& s = *saved_;
        s.x.copy_from(x_, stream_); s.v.copy_from(v_, stream_); s.L.copy_from(L_, stream_);
        s.F.copy_from(F_, stream_); s.T.copy_from(T_, stream_); s.axis.copy_from(axis_, stream_);
        s.omega.copy_from(omega_, stream_); s.ev.copy_from(exit_velocity_, stream_);
        s.r0.copy_from(ref0_, stream_); s.r1.copy_from(ref1_, stream_); s.wh.copy_from(wall_history_, stream_);
        s.hist.copy_from(history_, stream_); s.q.copy_from(q_, stream_); s.status.copy_from(status_, stream_);
        s.es.copy_from(exit_step_, stream_); s.count.copy_from(count_, stream_);
        s.partner.copy_from(partner_, stream_); s.rc.copy_from(rev_count_, stream_);
        s.rs.copy_from(rev_slot_, stream_); s.control.copy_from(control_, stream_);
        s.forces_valid = forces_valid_;
    }

    void restore_after_overflow(int new_capacity) {
        Saved& s = *saved_;
        x_.copy_from(s.x, stream_); v_.copy_from(s.v, stream_); L_.copy_from(s.L, stream_);
        F_.copy_from(s.F, stream_); T_.copy_from(s.T, stream_); axis_.copy_from(s.axis, stream_);
        omega_.copy_from(s.omega, stream_); exit_velocity_.copy_from(s.ev, stream_);
        ref0_.copy_from(s.r0, stream_); ref1_.copy_from(s.r1, stream_); wall_history_.copy_from(s.wh, stream_);
        q_.copy_from(s.q, stream_); status_.copy_from(s.status, stream_); exit_step_.copy_from(s.es, stream_);
        control_.copy_from(s.control, stream_);
        forces_valid_ = s.forces_valid;
        // Slot k of particle i sits at i + k * n whatever the capacity: the saved lists are the
        // prefix of the larger arrays.
        allocate_lists(new_capacity);
        auto prefix = [&](auto& to, const auto& from) {
            check(cudaMemcpyAsync(to.data(), from.data(), from.bytes(), cudaMemcpyDeviceToDevice, stream_), "restore");
        };
        prefix(count_, s.count); prefix(partner_, s.partner); prefix(history_, s.hist);
        prefix(rev_count_, s.rc); prefix(rev_slot_, s.rs);
        launch_work_list(stream_, true);  // lists not built by the rebuild kernels
        if (one_pass_) sync_second_buffer();
        check(cudaStreamSynchronize(stream_), "restore");
        overflow_.zero();
        saved_.reset();
    }

    int device_;
    cudaStream_t stream_{};
    cudaStream_t side_{};  // captures the conditional rebuild branch
    bool use_conditional_ = true;
    bool fuse_ = true;
    bool persistent_ = true;     // k_steps_persistent, unless a comparison variant is asked for
    bool one_pass_ = false;      // SILO_CUDA_ONE_PASS=1 (or 4): k_steps_one_pass instead (a comparison)
    int one_pass_lanes_ = 1;     // lanes a particle in it (SILO_CUDA_ONE_PASS=4: four)
    bool use_work_list_ = true;  // the contact pass over the work list (SILO_CUDA_TABLE=1: the table)
    SimState meta_;
    int n_ = 0, capacity_ = 0, ncells_ = 0;
    bool forces_valid_ = false;
    DeviceBuffer<RunParams> runs_;
    DeviceBuffer<Vec3> x_, v_, L_, F_, T_, axis_, omega_, exit_velocity_, ref0_, ref1_, wall_history_;
    DeviceBuffer<Quat> q_;
    DeviceBuffer<int> run_;
    DeviceBuffer<std::uint8_t> status_;
    DeviceBuffer<std::int64_t> exit_step_;
    DeviceBuffer<double> disp2_, max_overlap_, pov_;
    DeviceBuffer<double> wall_overlap_;                   // the wall slots' results (ParticleView)
    DeviceBuffer<Vec3> wall_force_, wall_point_;
    DeviceBuffer<int> count_, partner_, rev_count_, rev_slot_, alt_count_, alt_partner_;
    DeviceBuffer<Vec3> history_, alt_history_, pf_, pp_;
    DeviceBuffer<int> cell_count_, cell_start_, cell_cursor_, cell_particles_, particle_cell_;
    DeviceBuffer<unsigned long long> control_;
    DeviceBuffer<unsigned int> tree_barrier_;     // SILO_CUDA_TREE_BARRIER=1 only (GridBarrier)
    // SILO_CUDA_ONE_PASS=1 only: the second body buffer, the reverse entries' histories, the
    // wall slots listed at the last build.
    DeviceBuffer<Vec3> x2_, axis2_, v2_, omega2_, rev_history_;
    DeviceBuffer<std::uint8_t> status2_, wall_listed_;
    DeviceBuffer<unsigned long long> phase_ns_;  // SILO_CUDA_PHASE_TIMES=1 only (report_phase_times)
    DeviceBuffer<int> overflow_;
    DeviceBuffer<int4> work_;                                 // the contact pass's entries (contact_entry)
    DeviceBuffer<int> work_chunk_count_, work_chunk_start_;   // its build; the last start is its size
    DeviceBuffer<DeviceDiagnostics> diag_;
    DeviceBuffer<int> bounds_;
    CellGridView grid_;
    std::map<int, cudaGraphExec_t> graphs_;
    std::unique_ptr<Saved> saved_;
};

}  // namespace
}  // namespace cuda

std::unique_ptr<Backend> make_cuda_backend(int device, std::string& why_not) {
    int count = 0;
    const cudaError_t e = cudaGetDeviceCount(&count);
    if (e != cudaSuccess || count == 0) {
        why_not = e != cudaSuccess ? std::string("no usable CUDA device (") + cudaGetErrorString(e) + ")"
                                   : "no CUDA device visible";
        cudaGetLastError();
        return nullptr;
    }
    if (device < 0 || device >= count) {
        why_not = "--device " + std::to_string(device) + " out of range: " + std::to_string(count) + " device(s)";
        return nullptr;
    }
    try {
        return std::make_unique<cuda::CudaBackend>(device);
    } catch (const std::exception& ex) {
        why_not = ex.what();
        return nullptr;
    }
}

}  // namespace silo
