// Owning device allocation with size, and error checking that names the failing call.
#pragma once

#include <cuda_runtime.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace silo::cuda {

inline void check(cudaError_t e, const char* what) {
    if (e != cudaSuccess)
        throw std::runtime_error(std::string("CUDA error in ") + what + ": " + cudaGetErrorString(e));
}

template <class T>
class DeviceBuffer {
public:
    DeviceBuffer() = default;
    explicit DeviceBuffer(std::size_t n) { resize(n); }
    ~DeviceBuffer() { release(); }
    DeviceBuffer(const DeviceBuffer&) = delete;
    DeviceBuffer& operator=(const DeviceBuffer&) = delete;
    DeviceBuffer(DeviceBuffer&& o) noexcept : p_(o.p_), n_(o.n_) { o.p_ = nullptr; o.n_ = 0; }

    void resize(std::size_t n) {
        if (n == n_) return;
        release();
        if (n > 0) check(cudaMalloc(&p_, n * sizeof(T)), "cudaMalloc");
        n_ = n;
    }
    void upload(const std::vector<T>& h) {
        resize(h.size());
        if (n_) check(cudaMemcpy(p_, h.data(), n_ * sizeof(T), cudaMemcpyHostToDevice), "upload");
    }
    void download(std::vector<T>& h) const {
        h.resize(n_);
        if (n_) check(cudaMemcpy(h.data(), p_, n_ * sizeof(T), cudaMemcpyDeviceToHost), "download");
    }
    void zero() {
        if (n_) check(cudaMemset(p_, 0, n_ * sizeof(T)), "cudaMemset");
    }
    void copy_from(const DeviceBuffer& o, cudaStream_t s) {
        resize(o.n_);
        if (n_) check(cudaMemcpyAsync(p_, o.p_, n_ * sizeof(T), cudaMemcpyDeviceToDevice, s), "copy");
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
