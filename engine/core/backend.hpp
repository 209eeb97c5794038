// A backend advances a SimState in time; it decides only how the shared step kernels are looped
// (OpenMP on the CPU, CUDA kernels on the GPU) and where the arrays live.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/core/contact_record.hpp"
#include "engine/core/cpu_vectors.hpp"
#include "engine/core/sim_state.hpp"

namespace silo {

class Backend {
public:
    virtual ~Backend() = default;
    virtual std::string name() const = 0;
    // Takes the state (positions, velocities, lists, histories) as the starting point.
    virtual void upload(const SimState& state) = 0;
    // Copies the full state back (checkpoints, snapshots).
    virtual void download(SimState& state) = 0;
    // Advances `steps` time steps (0: only evaluates the forces if they are not yet valid). The
    // contacts of the last evaluation are kept for contacts().
    virtual void advance(std::int64_t steps) = 0;
    // Figures of each run of the state (one entry for a single run).
    virtual std::vector<Diagnostics> run_diagnostics() = 0;
    // All runs together.
    Diagnostics diagnostics() { return combine(run_diagnostics()); }
    // Exit step and velocity of every particle (exit_step -1: still inside).
    virtual void exits(std::vector<std::int64_t>& exit_step, std::vector<Vec3>& velocity) = 0;
    // Contacts of the last evaluation, particle-particle and particle-wall, as global indices.
    virtual std::vector<ContactRecord> contacts() = 0;
};

// `threads` 0: all the machine's. `vectors`: the sphere contacts' instructions (the same bits
// either way; a choice only to compare them).
std::unique_ptr<Backend> make_cpu_backend(int threads, CpuVectors vectors = best_cpu_vectors());
// Returns nullptr with a reason when the build or the machine has no CUDA device.
std::unique_ptr<Backend> make_cuda_backend(int device, std::string& why_not);

// The backends by the names the command line, the campaigns and the checks give them.
const std::vector<std::string>& backend_names();
// Throws std::invalid_argument naming `name` and the names allowed unless it is one of them.
void check_backend_name(const std::string& name);
// The backend called `name`: "cpu" on `threads` threads (0: all the machine's), "cuda" on GPU
// `device`. Throws std::invalid_argument for another name (check_backend_name), and
// std::runtime_error with the reason where the CUDA backend is not available.
std::unique_ptr<Backend> make_backend(const std::string& name, int threads, int device);

}  // namespace silo
