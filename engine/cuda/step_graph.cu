#include "engine/cuda/step_graph.cuh"

#include "engine/cuda/list_build.cuh"
#include "engine/cuda/persistent_step.cuh"
#include "engine/cuda/work_list.cuh"

namespace silo::cuda {
namespace {

// A conditional handle of the graph being captured on `stream` (reset to `initial` at each launch).
cudaGraphConditionalHandle new_condition(cudaStream_t stream, unsigned int initial) {
    cudaStreamCaptureStatus status;
    cudaGraph_t graph;
    check(cudaStreamGetCaptureInfo(stream, &status, nullptr, &graph, nullptr, nullptr, nullptr), "capture info");
    cudaGraphConditionalHandle handle;
    check(cudaGraphConditionalHandleCreate(&handle, graph, initial, cudaGraphCondAssignDefault), "conditional handle");
    return handle;
}

// Appends to the capture on `stream` a while node on `handle` whose body is what
// `launch_body(side)` launches, captured on the side stream.
template <class LaunchBody>
void add_while_node(cudaStream_t stream, cudaStream_t side, cudaGraphConditionalHandle handle, LaunchBody&& launch_body) {
    cudaStreamCaptureStatus status;
    cudaGraph_t graph;
    const cudaGraphNode_t* deps = nullptr;
    size_t ndeps = 0;
    check(cudaStreamGetCaptureInfo(stream, &status, nullptr, &graph, &deps, nullptr, &ndeps), "capture info");
    cudaGraphNodeParams cp = {};
    cp.type = cudaGraphNodeTypeConditional;
    cp.conditional.handle = handle;
    cp.conditional.type = cudaGraphCondTypeWhile;
    cp.conditional.size = 1;
    cudaGraphNode_t node;
    check(cudaGraphAddNode(&node, graph, deps, nullptr, ndeps, &cp), "conditional node");
    cudaGraph_t body = cp.conditional.phGraph_out[0];
    check(cudaStreamBeginCaptureToGraph(side, body, nullptr, nullptr, 0, cudaStreamCaptureModeRelaxed), "body capture");
    launch_body(side);
    check(cudaStreamEndCapture(side, &body), "body capture end");
    check(cudaStreamUpdateCaptureDependencies(stream, &node, nullptr, 1, cudaStreamSetCaptureDependencies), "capture deps");
}

}  // namespace

void launch_rebuild(const DeviceState& device, const StepSettings& settings, cudaStream_t stream) {
    launch_list_rebuild(device, settings.limit2, settings.skin, stream);
    launch_work_list(device, settings.limit2, settings.wall_margin, false, stream);
}

cudaGraphExec_t StepGraphs::of(int steps, const DeviceState& device, const StepSettings& settings) {
    auto it = graphs_.find(steps);
    if (it != graphs_.end()) return it->second;
    cudaGraph_t g = nullptr;
    check(cudaStreamBeginCapture(stream_, cudaStreamCaptureModeRelaxed), "capture");
    try {
        launch_set_chunk_end(device, steps, stream_);
        launch_begin(device, settings.dt, stream_);
        const cudaGraphConditionalHandle loop = new_condition(stream_, 1);
        add_while_node(stream_, side_, loop, [&](cudaStream_t stream) {
            launch_rebuild(device, settings, stream);
            launch_persistent(device, settings.dt, settings.limit2, loop, settings.device, stream);
        });
    } catch (...) {
        // Leave the stream usable (out of capture) for whoever reports the error.
        cudaStreamEndCapture(stream_, &g);
        if (g) cudaGraphDestroy(g);
        cudaGetLastError();
        throw;
    }
    check(cudaStreamEndCapture(stream_, &g), "end capture");
    cudaGraphExec_t exec;
    const cudaError_t e = cudaGraphInstantiate(&exec, g, 0);
    cudaGraphDestroy(g);
    check(e, "instantiate");
    graphs_[steps] = exec;
    return exec;
}

void StepGraphs::clear() {
    for (auto& [steps, exec] : graphs_) cudaGraphExecDestroy(exec);
    graphs_.clear();
}

}  // namespace silo::cuda
