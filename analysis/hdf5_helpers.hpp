// The small HDF5 pieces the analysis files share (cg_fields.h5, analysis.h5): an identifier
// closed on scope exit, a status check, datasets and scalar attributes. Every failure throws
// std::runtime_error("HDF5: cannot <what>").
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace silo::analysis::hdf5 {

// Closes an HDF5 identifier when it goes out of scope; a negative id (failure) throws.
class Id {
public:
    Id(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
        if (id_ < 0) throw std::runtime_error("HDF5: cannot " + what);
    }
    ~Id() { close_(id_); }
    Id(const Id&) = delete;
    Id& operator=(const Id&) = delete;
    operator hid_t() const { return id_; }

private:
    hid_t id_;
    herr_t (*close_)(hid_t);
};

inline void check(herr_t status, const std::string& what) {
    if (status < 0) throw std::runtime_error("HDF5: cannot " + what);
}

// Doubles as IEEE little-endian 64-bit floats, integers as 64-bit little-endian integers.
template <class T>
hid_t file_type() {
    static_assert(std::is_same_v<T, double> || std::is_same_v<T, std::int64_t>);
    return std::is_same_v<T, double> ? H5T_IEEE_F64LE : H5T_STD_I64LE;
}
template <class T>
hid_t memory_type() {
    return std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64;
}

template <class T>
void write_array(hid_t loc, const std::string& name, const std::vector<hsize_t>& dims, const std::vector<T>& values) {
    const Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                   "create dataspace for " + name);
    const Id set(H5Dcreate2(loc, name.c_str(), file_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose, "create dataset " + name);
    if (!values.empty())
        check(H5Dwrite(set, memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "write dataset " + name);
}

inline void write_attribute(hid_t loc, const std::string& name, double value) {
    const Id space(H5Screate(H5S_SCALAR), H5Sclose, "create dataspace");
    const Id attr(H5Acreate2(loc, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                  "create attribute " + name);
    check(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value), "write attribute " + name);
}

inline void write_attribute(hid_t loc, const std::string& name, long value) {
    const Id space(H5Screate(H5S_SCALAR), H5Sclose, "create dataspace");
    const Id attr(H5Acreate2(loc, name.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                  "create attribute " + name);
    check(H5Awrite(attr, H5T_NATIVE_LONG, &value), "write attribute " + name);
}

inline void write_attribute(hid_t loc, const std::string& name, const std::string& value) {
    const Id type(H5Tcopy(H5T_C_S1), H5Tclose, "copy string type");
    check(H5Tset_size(type, value.size() + 1), "size string type");
    const Id space(H5Screate(H5S_SCALAR), H5Sclose, "create dataspace");
    const Id attr(H5Acreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                  "create attribute " + name);
    check(H5Awrite(attr, type, value.c_str()), "write attribute " + name);
}

}  // namespace silo::analysis::hdf5
