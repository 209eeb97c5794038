// The small HDF5 pieces the analysis files share (cg_fields.h5, analysis.h5): an owned identifier
// that throws when the call failed, a status check, datasets and scalar attributes. Every failure throws
// std::runtime_error("HDF5: cannot <what>").
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "engine/io/hdf5_handle.hpp"

namespace silo::analysis::hdf5 {

using silo::hdf5::Handle;
using silo::hdf5::QuietErrors;

// The identifier an HDF5 call returned, owned (engine/io/hdf5_handle.hpp); a failed call throws
// std::runtime_error("HDF5: cannot " + what).
inline Handle handle(hid_t id, const std::string& what) { return silo::hdf5::owned(id, "HDF5: cannot " + what); }

inline void check(herr_t status, const std::string& what) {
    if (status < 0) throw std::runtime_error("HDF5: cannot " + what);
}

// Writes out everything of the file that HDF5 still caches (chunks, metadata): the last step of a
// writer, so that a full disk fails the write instead of truncating the file unnoticed.
inline void flush(hid_t file, const std::string& what) { check(H5Fflush(file, H5F_SCOPE_GLOBAL), what); }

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

// Datasets of at least this many values are chunked, byte-shuffled and deflated: a field map's
// neighbouring nodes share their high bytes, and empty cells are runs of zeros, so a map shrinks
// several-fold, losslessly; every HDF5 reader (h5py, ParaView through XDMF) inflates them on
// reading without being told. Smaller ones stay contiguous, where a chunk index would cost more
// than it saves.
inline constexpr hsize_t kCompressFrom = 256;
// Chunks of at most about this many values (whole rows of the slowest dimension).
inline constexpr hsize_t kChunkValues = 1 << 17;
inline constexpr unsigned kDeflateLevel = 6;

// The creation properties of a dataset of these dimensions: compressed as above, or the
// default (contiguous) when small or when this HDF5 has no deflate filter.
inline hid_t dataset_properties(const std::vector<hsize_t>& dims) {
    hsize_t values = 1;
    for (const hsize_t d : dims) values *= d;
    if (dims.empty() || values < kCompressFrom || H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0) return H5Pcreate(H5P_DATASET_CREATE);
    std::vector<hsize_t> chunk = dims;
    const hsize_t row = values / dims[0];  // values per index of the slowest dimension
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], kChunkValues / std::max<hsize_t>(row, 1)));
    const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
    if (plist < 0) return plist;
    if (H5Pset_chunk(plist, static_cast<int>(chunk.size()), chunk.data()) < 0 || H5Pset_shuffle(plist) < 0 ||
        H5Pset_deflate(plist, kDeflateLevel) < 0) {
        H5Pclose(plist);
        return -1;
    }
    return plist;
}

template <class T>
void write_array(hid_t loc, const std::string& name, const std::vector<hsize_t>& dims, const std::vector<T>& values) {
    const Handle space =
        handle(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "create dataspace for " + name);
    const Handle properties = handle(dataset_properties(dims), "set the storage of " + name);
    Handle set = handle(H5Dcreate2(loc, name.c_str(), file_type<T>(), space, H5P_DEFAULT, properties, H5P_DEFAULT),
                        "create dataset " + name);
    if (!values.empty())
        check(H5Dwrite(set, memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "write dataset " + name);
    check(set.close(), "write dataset " + name);
}

// ---- Reading back: what comes back from disk is input (docs/security.md) --------------------
// Every failure below throws std::runtime_error naming the file, the dataset or attribute, what
// was found and what was expected; the caller holds a QuietErrors for the whole read.

// "<file>: dataset <group>/<name>" (or "attribute"), for messages.
std::string where(hid_t loc, const char* kind, const std::string& name);

// Opens the dataset or group `name` of the group `loc`; a missing one throws naming it.
Handle open_dataset(hid_t loc, const std::string& name);
Handle open_group(hid_t loc, const std::string& name);

// Throws unless the dataset holds numbers (floating point for `floating`, else integers) in
// exactly the extent `dims`, of at most what the file can hold at `value_bytes` a value.
void require_shape(hid_t set, hid_t loc, const std::string& name, const std::vector<hsize_t>& dims, bool floating,
                   std::size_t value_bytes);

// The length of the 1-D dataset of numbers `name`, after its shape and its size against the file
// were checked.
std::size_t series_length(hid_t loc, const std::string& name, bool floating, std::size_t value_bytes);

// A dataset of numbers of exactly the extent `dims`, read whole.
template <class T>
std::vector<T> read_array(hid_t loc, const std::string& name, const std::vector<hsize_t>& dims) {
    const Handle set = open_dataset(loc, name);
    require_shape(set, loc, name, dims, std::is_same_v<T, double>, sizeof(T));
    std::size_t values = 1;
    for (const hsize_t d : dims) values *= static_cast<std::size_t>(d);
    std::vector<T> out(values);
    if (values > 0 && H5Dread(set, memory_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
        throw std::runtime_error(where(loc, "dataset", name) + " cannot be read (a damaged or truncated file)");
    return out;
}

// The one-dimensional series `name`, of any length the file can hold.
template <class T>
std::vector<T> read_series(hid_t loc, const std::string& name) {
    const std::size_t n = series_length(loc, name, std::is_same_v<T, double>, sizeof(T));
    return read_array<T>(loc, name, {static_cast<hsize_t>(n)});
}

// Throws unless every value is finite, naming the dataset and the first that is not.
void require_finite(hid_t loc, const std::string& name, const std::vector<double>& values);

// The attribute `name`: one finite number (an array would be read past the value, and NaN or
// infinite parameters reach loops and grid indices).
double read_number(hid_t loc, const char* name);

inline void write_attribute(hid_t loc, const std::string& name, double value) {
    const Handle space = handle(H5Screate(H5S_SCALAR), "create dataspace");
    const Handle attr = handle(H5Acreate2(loc, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT),
                               "create attribute " + name);
    check(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value), "write attribute " + name);
}

inline void write_attribute(hid_t loc, const std::string& name, long value) {
    const Handle space = handle(H5Screate(H5S_SCALAR), "create dataspace");
    const Handle attr = handle(H5Acreate2(loc, name.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT),
                               "create attribute " + name);
    check(H5Awrite(attr, H5T_NATIVE_LONG, &value), "write attribute " + name);
}

inline void write_attribute(hid_t loc, const std::string& name, const std::string& value) {
    const Handle type = handle(H5Tcopy(H5T_C_S1), "copy string type");
    check(H5Tset_size(type, value.size() + 1), "size string type");
    const Handle space = handle(H5Screate(H5S_SCALAR), "create dataspace");
    const Handle attr =
        handle(H5Acreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), "create attribute " + name);
    check(H5Awrite(attr, type, value.c_str()), "write attribute " + name);
}

}  // namespace silo::analysis::hdf5
