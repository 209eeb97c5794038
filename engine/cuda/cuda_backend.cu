// CUDA backend: one thread per particle (or per contact) running the same step kernels as the CPU
// backend (engine/core/step_kernels.hpp, neighbor_kernels.hpp). The whole time step stays on the
// device: the neighbour-list rebuild is decided there (the largest end displacement, reduced with
// an integer atomicMax on the bit pattern of a non-negative double, exact and order-free), and
// chunks of steps run as one CUDA graph (step_graph.cuh) around the persistent step kernel
// (persistent_step.cuh). No floating-point atomics: every force sum is a per-particle loop in
// fixed order, so runs are bit-reproducible and equal to the CPU backend's.
#include <cuda_runtime.h>

#include <algorithm>
#include <memory>
#include <string>

#include "engine/core/backend.hpp"
#include "engine/cuda/diagnostics.cuh"
#include "engine/cuda/device_state.cuh"
#include "engine/cuda/gpu_step.hpp"
#include "engine/cuda/persistent_step.cuh"
#include "engine/cuda/step_graph.cuh"
#include "engine/cuda/work_list.cuh"

namespace silo {
namespace cuda {
namespace {

constexpr int kStepsPerGraph = 100;
// A generous list capacity avoids regrowing; the CPU's is a lower bound for these particles.
constexpr int kMinCapacity = 24;

class CudaBackend final : public Backend {
public:
    explicit CudaBackend(int device) : device_(device) {
        check(cudaSetDevice(device_), "cudaSetDevice");
        check(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking), "cudaStreamCreate");
        check(cudaStreamCreateWithFlags(&side_, cudaStreamNonBlocking), "cudaStreamCreate");
        graphs_ = std::make_unique<StepGraphs>(stream_, side_);
    }
    ~CudaBackend() override {
        graphs_.reset();
        cudaStreamDestroy(stream_);
        cudaStreamDestroy(side_);
    }

    std::string name() const override { return "cuda"; }

    void upload(const SimState& state) override {
        meta_ = state;  // keeps the scalars; the arrays live on the device
        settings_ = {state.dt, rebuild_limit2(state.skin), state.skin, wall_list_margin(state.skin), device_};
        graphs_->clear();
        dev_.upload(state, kMinCapacity);
        launch_work_list(dev_, settings_.limit2, settings_.wall_margin, true, stream_);
        forces_valid_ = state.forces_valid;
        check(cudaDeviceSynchronize(), "upload");
    }

    void download(SimState& state) override {
        check(cudaStreamSynchronize(stream_), "sync");
        state = meta_;
        dev_.download(state);
        state.forces_valid = forces_valid_;
    }

    void advance(std::int64_t steps) override {
        for (;;) {
            const bool forces_valid = forces_valid_;
            dev_.save(stream_);
            run_steps(steps);
            if (!dev_.overflowed(stream_)) return;
            // A list did not fit: restore the chunk's start, grow, and run the chunk again. The
            // results are those of a run that had the larger capacity from the start.
            graphs_->clear();
            dev_.restore(dev_.capacity() + dev_.capacity() / 2, stream_);
            launch_work_list(dev_, settings_.limit2, settings_.wall_margin, true, stream_);
            check(cudaStreamSynchronize(stream_), "restore");
            dev_.clear_overflow();
            forces_valid_ = forces_valid;
        }
    }

    std::vector<Diagnostics> run_diagnostics() override { return cuda::run_diagnostics(dev_, diagnostics_, stream_); }

    void exits(std::vector<std::int64_t>& exit_step, std::vector<Vec3>& velocity) override {
        check(cudaStreamSynchronize(stream_), "sync");
        dev_.download_exits(exit_step, velocity);
    }

    std::vector<ContactRecord> contacts() override {
        check(cudaStreamSynchronize(stream_), "sync");
        return dev_.contacts();
    }

private:
    // Every evaluation stores its contact points (the gather's torques come from them): a step
    // whose contacts are recorded runs like any other.
    void run_steps(std::int64_t steps) {
        if (!forces_valid_) {
            launch_rebuild(dev_, settings_, stream_);
            launch_forces(dev_, settings_.dt, settings_.limit2, false, stream_);
            forces_valid_ = true;
        }
        std::int64_t left = steps;
        const cudaGraphExec_t chunk = left >= kStepsPerGraph ? graphs_->of(kStepsPerGraph, dev_, settings_) : nullptr;
        while (left >= kStepsPerGraph) {
            check(cudaGraphLaunch(chunk, stream_), "graph launch");
            left -= kStepsPerGraph;
        }
        if (left > 0) check(cudaGraphLaunch(graphs_->of(static_cast<int>(left), dev_, settings_), stream_), "graph launch");
        check(cudaGetLastError(), "step kernels");
    }

    int device_;
    cudaStream_t stream_{};
    cudaStream_t side_{};
    SimState meta_;
    StepSettings settings_;
    DeviceState dev_;
    DeviceBuffer<Diagnostics> diagnostics_;
    std::unique_ptr<StepGraphs> graphs_;
    bool forces_valid_ = false;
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
    if (!cuda::supports_cooperative_launch(device)) {
        why_not = "CUDA device " + std::to_string(device) + " does not run cooperative kernels (the step needs grid barriers)";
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
