// What the run file's sources share: the HDF5 layer (run_file_hdf5.cpp: handles, typed tables,
// attributes, the layout's names), used by the writer (run_file_writer.cpp) and the reader
// (run_file_reader.cpp), and the XDMF sidecar the writer rewrites (run_file_xdmf.cpp). Internal
// to engine/io/: other modules use engine/io/run_file.hpp.
//
// Conventions:
//  - Every HDF5 handle lives in a Handle (engine/io/hdf5_handle.hpp), which closes it, so no
//    early return or exception leaks one.
//  - Every public entry point silences HDF5's automatic error-stack printing for its duration
//    (QuietErrors) and every failing HDF5 call becomes a std::runtime_error naming the file,
//    the object and HDF5's own innermost message (check()).
//  - Datasets are addressed by absolute paths from the file id, so the path used for the call is
//    also the one quoted in an error message.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "engine/io/hdf5_handle.hpp"
#include "engine/io/hdf5_shape.hpp"
#include "engine/io/run_file.hpp"

namespace silo::run_file_internal {

// Vec3 arrays are written and read as n x 3 doubles straight from the vector's storage.
static_assert(sizeof(Vec3) == 3 * sizeof(double) && std::is_trivially_copyable_v<Vec3> &&
              std::is_standard_layout_v<Vec3>);

// 4096 rows: 32 KiB per chunk for a column of doubles, 96 KiB for an n x 3 table; large enough
// for deflate to work well, small enough that appending one time-series row stays cheap.
inline constexpr hsize_t kChunkRows = 4096;
inline constexpr unsigned kDeflateLevel = 4;
inline constexpr int kSnapshotNameDigits = 6;

// ---------------------------------------------------------------------------------------------
// Errors

using hdf5::file_name_of;

// Throws the std::runtime_error for a failed HDF5 call, with HDF5's innermost message.
// `near`: any open object of the file concerned (for its name), or a negative id when there is
// no open file yet (then `object` should be the file's path).
[[noreturn]] void fail(hid_t near, const char* action, const std::string& object);

// HDF5 calls signal failure with a negative hid_t, herr_t or htri_t.
template <class Result>
Result check(Result result, hid_t near, const char* action, const std::string& object) {
    if (result < 0) fail(near, action, object);
    return result;
}

// ---------------------------------------------------------------------------------------------
// Handles

using hdf5::Handle;
using hdf5::QuietErrors;

// A dataset together with its path, for error messages.
struct Table {
    Handle id;
    std::string path;
};

// ---------------------------------------------------------------------------------------------
// Element types: how each C++ element type is stored (file type, little-endian so files are
// portable) and handed to HDF5 (memory type). Vec3 is a row of three doubles.

template <class T>
struct Element;
template <>
struct Element<double> {
    static hid_t file_type() { return H5T_IEEE_F64LE; }
    static hid_t memory_type() { return H5T_NATIVE_DOUBLE; }
    static constexpr int columns = 1;
};
template <>
struct Element<std::int64_t> {
    static hid_t file_type() { return H5T_STD_I64LE; }
    static hid_t memory_type() { return H5T_NATIVE_INT64; }
    static constexpr int columns = 1;
};
template <>
struct Element<int> {
    static hid_t file_type() { return H5T_STD_I32LE; }
    static hid_t memory_type() { return H5T_NATIVE_INT; }
    static constexpr int columns = 1;
};
template <>
struct Element<Vec3> {
    static hid_t file_type() { return H5T_IEEE_F64LE; }
    static hid_t memory_type() { return H5T_NATIVE_DOUBLE; }
    static constexpr int columns = 3;
};

// Rank of a table of T: 1-D for scalars, rows x columns for vectors.
template <class T>
inline constexpr int table_rank = Element<T>::columns == 1 ? 1 : 2;

// A dataspace of `rows` rows of element type T.
template <class T>
Handle table_space(hid_t near, hsize_t rows, hsize_t max_rows, const std::string& path) {
    const hsize_t dims[2] = {rows, Element<T>::columns};
    const hsize_t max_dims[2] = {max_rows, Element<T>::columns};
    return Handle(check(H5Screate_simple(table_rank<T>, dims, max_dims), near, "cannot create a dataspace for", path));
}

// ---------------------------------------------------------------------------------------------
// Datasets ("tables": one row per exit, time-series sample, particle or contact)

hsize_t row_count(const Table& table);

// Every table is chunked along its rows with an unlimited row count, shuffled and deflated:
// the growing ones need it to be extendible, and snapshot tables (written once, at their full
// size) share the code path and simply never grow.
template <class T>
Table create_table(hid_t file, const std::string& path, hsize_t rows) {
    Handle space = table_space<T>(file, rows, H5S_UNLIMITED, path);
    Handle properties(check(H5Pcreate(H5P_DATASET_CREATE), file, "cannot create", path));
    const hsize_t chunk_rows = rows == 0 ? kChunkRows : std::min(rows, kChunkRows);
    const hsize_t chunk[2] = {chunk_rows, Element<T>::columns};
    check(H5Pset_chunk(properties, table_rank<T>, chunk), file, "cannot chunk", path);
    check(H5Pset_shuffle(properties), file, "cannot set the shuffle filter on", path);
    check(H5Pset_deflate(properties, kDeflateLevel), file, "cannot set deflate on", path);
    // No time stamps in object headers: the same run then gives the same bytes.
    check(H5Pset_obj_track_times(properties, false), file, "cannot create", path);
    Handle dataset(
        check(H5Dcreate2(file, path.c_str(), Element<T>::file_type(), space, H5P_DEFAULT, properties, H5P_DEFAULT),
              file, "cannot create dataset", path));
    return Table{std::move(dataset), path};
}

Table open_table(hid_t file, const std::string& path);

// Writes rows [first, first + count) of the table from `data`, which holds `count` rows.
template <class T>
void write_rows(const Table& table, hsize_t first, hsize_t count, const T* data) {
    if (count == 0) return;
    Handle file_space(check(H5Dget_space(table.id), table.id, "cannot write", table.path));
    const hsize_t start[2] = {first, 0};
    const hsize_t size[2] = {count, Element<T>::columns};
    check(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, size, nullptr),
          table.id, "cannot select rows of", table.path);
    Handle memory_space = table_space<T>(table.id, count, count, table.path);
    check(H5Dwrite(table.id, Element<T>::memory_type(), memory_space, file_space, H5P_DEFAULT,
                   data),
          table.id, "cannot write dataset", table.path);
}

template <class T>
void append_rows(const Table& table, const T* data, hsize_t count) {
    if (count == 0) return;
    const hsize_t old_rows = row_count(table);
    const hsize_t new_dims[2] = {old_rows + count, Element<T>::columns};
    check(H5Dset_extent(table.id, new_dims), table.id, "cannot extend dataset", table.path);
    write_rows(table, old_rows, count, data);
}

template <class T>
void append_rows(const Table& table, const std::vector<T>& rows) {
    append_rows(table, rows.data(), rows.size());
}

void truncate_rows(const Table& table, hsize_t rows);

// A table written once at its full size (snapshot arrays).
template <class T>
void write_table(hid_t file, const std::string& path, const std::vector<T>& rows) {
    const Table table = create_table<T>(file, path, rows.size());
    write_rows(table, 0, rows.size(), rows.data());
}

// The rows of a stored table after its shape was checked against what the reader expects:
// `rank` (1, or 2 with `columns` columns), the element class (integer or float), and a size that
// the file can hold. A damaged or hostile file may declare any extent ("position" with 3000
// columns, a 2-D "/exits/time", 10^15 rows of fill values): nothing is sized before this check
// (docs/security.md).
hsize_t checked_row_count(const Table& table, int rank, hsize_t columns, bool floating,
                          std::size_t row_bytes);

template <class T>
std::vector<T> read_table(hid_t file, const std::string& path) {
    const Table table = open_table(file, path);
    std::vector<T> rows(checked_row_count(table, table_rank<T>, Element<T>::columns,
                                          Element<T>::file_type() == H5T_IEEE_F64LE, sizeof(T)));
    if (rows.empty()) return rows;
    check(H5Dread(table.id, Element<T>::memory_type(), H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()),
          file, "cannot read dataset", path);
    return rows;
}

// ---------------------------------------------------------------------------------------------
// Groups and attributes

Handle create_group(hid_t file, const std::string& path);
Handle open_group(hid_t file, const std::string& path);
std::string attribute_path(const std::string& object, const char* name);

// Variable-length UTF-8 strings: any length (a config is far larger than the 64 KiB an
// attribute could hold inline) and readable as plain str by h5py.
Handle utf8_string_type(hid_t near);

void write_attribute(hid_t object, const std::string& object_path, const char* name,
                     hid_t file_type, hid_t memory_type, hid_t space, const void* value);

template <class T>
void write_scalar_attribute(hid_t object, const std::string& object_path, const char* name,
                            T value) {
    static_assert(Element<T>::columns == 1);
    Handle space(check(H5Screate(H5S_SCALAR), object, "cannot create attribute", name));
    write_attribute(object, object_path, name, Element<T>::file_type(), Element<T>::memory_type(),
                    space, &value);
}

void write_string_attribute(hid_t object, const std::string& object_path, const char* name,
                            const std::string& value);
void write_string_list_attribute(hid_t object, const std::string& object_path, const char* name,
                                 const std::vector<std::string>& values);
Handle open_attribute(hid_t object, const std::string& object_path, const char* name);

// Throws unless the attribute holds exactly one number (a stored array would be read past `value`).
void require_one_number(hid_t attribute, hid_t object, const std::string& path);

template <class T>
T read_scalar_attribute(hid_t object, const std::string& object_path, const char* name) {
    Handle attribute = open_attribute(object, object_path, name);
    require_one_number(attribute, object, attribute_path(object_path, name));
    T value{};
    check(H5Aread(attribute, Element<T>::memory_type(), &value), object,
          "cannot read attribute", attribute_path(object_path, name));
    return value;
}

// Reads a scalar or 1-D string attribute, whether stored variable-length (as we write it) or
// fixed-length (as other tools may).
std::vector<std::string> read_strings(hid_t object, const std::string& object_path,
                                      const char* name);
std::string read_string_attribute(hid_t object, const std::string& object_path,
                                  const char* name);

// ---------------------------------------------------------------------------------------------
// The layout's names

inline const std::string kParticleGroup = "/particle";
inline const std::string kExitsGroup = "/exits";
inline const std::string kTimeseriesGroup = "/timeseries";
inline const std::string kSnapshotsGroup = "/snapshots";
inline constexpr const char* kParticleAttributes[] = {"radius", "half_axis", "volume", "mass",
                                                      "equivalent_diameter"};

std::string snapshot_path(std::int64_t index);
std::string column_path(const std::string& column);

// Indices of the snapshot groups present, parsed from their names (not assumed contiguous: a
// run killed mid-write may have left a partial group behind).
std::vector<std::int64_t> snapshot_indices(hid_t file);
std::int64_t snapshot_group_count(hid_t file);

// ---------------------------------------------------------------------------------------------
// The XDMF sidecar

// Rewrites the sidecar of the run file at `h5_path` (open as `h5_file`, holding `snapshots`
// snapshot groups): RunFileWriter::write_xdmf.
void write_xdmf_sidecar(hid_t h5_file, const std::string& h5_path, std::int64_t snapshots);

}  // namespace silo::run_file_internal
