// The one owner of an HDF5 identifier and the one guard that keeps HDF5's error stack off
// stderr, for every module that reads or writes HDF5 (the run file here in engine/io, the
// analysis files in analysis/, the field maps the reports read). Part of the silo_io target,
// the lowest one that links HDF5, so that every HDF5 user depends downward on it.
#pragma once

#include <hdf5.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace silo::hdf5 {

// Keeps HDF5 from printing its error stack to stderr while we are inside the library; failures
// are reported as exceptions instead (a damaged file must end in one line naming it, not a page
// of HDF5 diagnostics). Restores whatever handler was installed before, so that other HDF5 users
// in the process are unaffected (the handler is per thread in thread-safe builds).
class QuietErrors {
public:
    QuietErrors() {
        H5Eget_auto2(H5E_DEFAULT, &previous_func_, &previous_data_);
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    }
    ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, previous_func_, previous_data_); }
    QuietErrors(const QuietErrors&) = delete;
    QuietErrors& operator=(const QuietErrors&) = delete;

private:
    H5E_auto2_t previous_func_ = nullptr;
    void* previous_data_ = nullptr;
};

// Owns one HDF5 identifier of any kind and closes it with the matching H5?close, so that no
// early return or exception leaks one.
class Handle {
public:
    Handle() = default;
    explicit Handle(hid_t id) : id_(id) {}
    Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
    Handle& operator=(Handle&& other) noexcept {
        if (this != &other) {
            reset();
            id_ = std::exchange(other.id_, H5I_INVALID_HID);
        }
        return *this;
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    ~Handle() { reset(); }

    operator hid_t() const { return id_; }  // NOLINT: pass straight to the C API
    bool valid() const { return id_ >= 0; }

    // Closes the identifier now and returns HDF5's status. A writer closes its datasets and its
    // file this way and checks the status: HDF5 keeps compressed chunks and metadata in its
    // caches until then, so a full disk shows only there, and the destructor (which cannot
    // throw) would let a truncated file pass for a written one.
    herr_t close() {
        if (id_ < 0) return 0;
        const herr_t status = close_by_type(id_);
        id_ = H5I_INVALID_HID;
        return status;
    }
    void reset() { close(); }

private:
    static herr_t close_by_type(hid_t id) {
        switch (H5Iget_type(id)) {
            case H5I_FILE: return H5Fclose(id);
            case H5I_GROUP: return H5Gclose(id);
            case H5I_DATASET: return H5Dclose(id);
            case H5I_DATASPACE: return H5Sclose(id);
            case H5I_DATATYPE: return H5Tclose(id);
            case H5I_ATTR: return H5Aclose(id);
            case H5I_GENPROP_LST: return H5Pclose(id);
            default: return H5Idec_ref(id) < 0 ? -1 : 0;
        }
    }

    hid_t id_ = H5I_INVALID_HID;
};

// The identifier an HDF5 call returned, owned; a failed call (a negative id) throws
// std::runtime_error(failure).
inline Handle owned(hid_t id, const std::string& failure) {
    if (id < 0) throw std::runtime_error(failure);
    return Handle(id);
}

}  // namespace silo::hdf5
