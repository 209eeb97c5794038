// GPU assignment for `silo campaign run --gpus LIST|all`.
#pragma once

#include <string>
#include <vector>

namespace silo::campaign {

struct VisibleDevices {
    std::vector<int> indices;  // CUDA device indices a child can pass to --device
    std::string source;        // how they were found, for messages
    // Set from SILO_FAKE_GPUS (testing on machines without GPUs): the devices do not exist,
    // the children run on the CPU backend but still get --device K.
    bool fake = false;
};

// SILO_FAKE_GPUS ("0,1"), else CUDA_VISIBLE_DEVICES (its entries, renumbered 0..n-1 as the CUDA
// runtime does), else the GPUs `nvidia-smi -L` lists. Empty when there are none.
VisibleDevices visible_devices();

// "all" or a comma-separated list of indices ("0,2"), checked against `visible`. Throws
// std::invalid_argument with a message for people (no GPU, unknown index, bad syntax).
std::vector<int> parse_gpu_list(const std::string& text, const VisibleDevices& visible);

}  // namespace silo::campaign
