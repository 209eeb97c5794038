// Owning device allocation with size, and error checking that names the failing call.
#pragma once

#include <cuda_runtime.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace silo::cuda {

inline void check(cudaError_t error, const char* what) {
    if (error != cudaSuccess)
        throw std::runtime_error(std::string("CUDA error in ") + what + ": " + cudaGetErrorString(error));
}

template <class T>
class DeviceBuffer {
public:
    DeviceBuffer() = default;
    explicit DeviceBuffer(std::size_t n) { resize(n); }
    ~DeviceBuffer() { release(); }
    DeviceBuffer(const DeviceBuffer&) = delete;
    DeviceBuffer& operator=(const DeviceBuffer&) = delete;
    DeviceBuffer(DeviceBuffer&& other) noexcept : p_(other.p_), n_(other.n_) {
        other.p_ = nullptr;
        other.n_ = 0;
    }

    void resize(std::size_t n) {
        if (n == n_) return;
        release();
        if (n > 0) check(cudaMalloc(&p_, n * sizeof(T)), "cudaMalloc");
        n_ = n;
    }
    void upload(const std::vector<T>& host) {
        resize(host.size());
        if (n_) check(cudaMemcpy(p_, host.data(), n_ * sizeof(T), cudaMemcpyHostToDevice), "upload");
    }
    void download(std::vector<T>& host) const {
        host.resize(n_);
        if (n_) check(cudaMemcpy(host.data(), p_, n_ * sizeof(T), cudaMemcpyDeviceToHost), "download");
    }
    void zero() {
        if (n_) check(cudaMemset(p_, 0, n_ * sizeof(T)), "cudaMemset");
    }
    void copy_from(const DeviceBuffer& other, cudaStream_t stream) {
        resize(other.n_);
        if (n_) check(cudaMemcpyAsync(p_, other.p_, n_ * sizeof(T), cudaMemcpyDeviceToDevice, stream), "copy");
    }
    T* data() const { return p_; }
    std::size_t size() const { return n_; }
    std::size_t bytes() const { return n_ * sizeof(T); }

private:
    void release() {
        if (p_) cudaFree(p_);
        p_ = nullptr;
        n_ = 0;
    }
    T* p_ = nullptr;
    std::size_t n_ = 0;
};

}  // namespace silo::cuda
