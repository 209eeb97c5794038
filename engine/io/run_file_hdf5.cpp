// The HDF5 layer of the run file (run_file_internal.hpp): errors, datasets, groups, attributes
// and the layout's names.
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <stdexcept>

#include "engine/io/run_file_internal.hpp"

namespace silo::run_file_internal {

namespace {

// HDF5 closes what is still open when the process exits. A file whose writes failed (disk
// full, quota) cannot be closed, and HDF5 1.10 then crashes in that exit handler, after the
// error was reported. Every handle here is closed by its owner, so the handler has nothing to
// do: it is switched off before the first HDF5 call (H5dont_atexit must precede H5open).
const bool kNoHdf5ExitHandler = [] {
    H5dont_atexit();
    return true;
}();

// The most specific message on the current HDF5 error stack (e.g. "unable to open file").
// Must be read before any further HDF5 call, since each API call clears the stack.
std::string innermost_hdf5_message() {
    std::string message;
    auto take_first = [](unsigned n, const H5E_error2_t* err, void* out) -> herr_t {
        if (n == 0 && err->desc) *static_cast<std::string*>(out) = err->desc;
        return 0;
    };
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, take_first, &message);
    H5Eclear2(H5E_DEFAULT);
    return message;
}

}  // namespace

// `near`: any open object of the file concerned (for its name), or a negative id when there is
// no open file yet (then `object` should be the file's path).
[[noreturn]] void fail(hid_t near, const char* action, const std::string& object) {
    std::string detail = innermost_hdf5_message();
    // A failed write reads "file write failed: time = <ctime>\n, filename = ..., errno = 27,
    // error message = 'File too large', buf = ...": keep what it did and the system's message.
    const std::string os_key = "error message = '";
    if (const auto os = detail.find(os_key); os != std::string::npos) {
        const auto end = detail.find('\'', os + os_key.size());
        const auto what_end = detail.find(": time =");
        detail = detail.substr(0, std::min(what_end, detail.find(','))) + ": " +
                 detail.substr(os + os_key.size(), end == std::string::npos ? end : end - os - os_key.size());
    }
    std::replace(detail.begin(), detail.end(), '\n', ' ');
    std::string message = near >= 0 ? "run file " + file_name_of(near) + ": " : std::string();
    message += std::string(action) + " " + object;
    if (!detail.empty()) message += " (HDF5: " + detail + ")";
    throw std::runtime_error(message);
}

// ---------------------------------------------------------------------------------------------
// Datasets

hsize_t row_count(const Table& table) {
    Handle space(check(H5Dget_space(table.id), table.id, "cannot get the extent of", table.path));
    hsize_t dims[H5S_MAX_RANK] = {};  // room for any rank a file may declare
    check(H5Sget_simple_extent_dims(space, dims, nullptr), table.id, "cannot get the extent of",
          table.path);
    return dims[0];
}

namespace {

[[noreturn]] void bad_shape(const Table& table, const std::string& what) {
    throw std::runtime_error("run file " + file_name_of(table.id) + ": dataset " + table.path + " " + what);
}

std::string shape_text(int rank, const hsize_t* dims) {
    std::string text;
    for (int k = 0; k < rank; ++k) text += (k ? " x " : "") + std::to_string(dims[k]);
    return rank == 0 ? "a scalar" : text;
}

}  // namespace

hsize_t checked_row_count(const Table& table, int rank, hsize_t columns, bool floating, std::size_t row_bytes) {
    Handle space(check(H5Dget_space(table.id), table.id, "cannot get the extent of", table.path));
    const int stored_rank = check(H5Sget_simple_extent_ndims(space), table.id, "cannot get the extent of", table.path);
    hsize_t dims[H5S_MAX_RANK] = {};
    check(H5Sget_simple_extent_dims(space, dims, nullptr), table.id, "cannot get the extent of", table.path);
    const std::string expected = rank == 1 ? "n" : "n x " + std::to_string(columns);
    if (stored_rank != rank || (rank == 2 && dims[1] != columns))
        bad_shape(table, "is " + shape_text(stored_rank, dims) + ", expected " + expected);
    Handle type(check(H5Dget_type(table.id), table.id, "cannot get the type of", table.path));
    const H5T_class_t type_class = H5Tget_class(type);
    if (type_class != (floating ? H5T_FLOAT : H5T_INTEGER))
        bad_shape(table, std::string("holds ") +
                             (type_class == H5T_FLOAT     ? "floating-point numbers"
                              : type_class == H5T_INTEGER ? "integers"
                                                          : "neither integers nor floating-point numbers") +
                             ", expected " + (floating ? "floating-point numbers" : "integers"));
    // Unwritten chunks read as fill values and would otherwise claim any size.
    const long double bytes = static_cast<long double>(dims[0]) * static_cast<long double>(row_bytes);
    if (bytes > hdf5::decodable_bytes(table.id))
        bad_shape(table, "declares " + std::to_string(dims[0]) + " rows, more than this file can hold");
    return dims[0];
}

void require_one_number(hid_t attribute, hid_t object, const std::string& path) {
    Handle space(check(H5Aget_space(attribute), object, "cannot read attribute", path));
    const hssize_t points = check(H5Sget_simple_extent_npoints(space), object, "cannot read attribute", path);
    Handle type(check(H5Aget_type(attribute), object, "cannot read attribute", path));
    const H5T_class_t type_class = H5Tget_class(type);
    if (points != 1 || (type_class != H5T_INTEGER && type_class != H5T_FLOAT))
        throw std::runtime_error("run file " + file_name_of(object) + ": attribute " + path +
                                 " is not one number (" + std::to_string(points) + " values)");
}

Table open_table(hid_t file, const std::string& path) {
    Handle dataset(check(H5Dopen2(file, path.c_str(), H5P_DEFAULT), file, "cannot open dataset", path));
    return Table{std::move(dataset), path};
}

void truncate_rows(const Table& table, hsize_t rows) {
    const hsize_t dims[2] = {rows, 3};  // the second entry is only read for n x 3 tables
    check(H5Dset_extent(table.id, dims), table.id, "cannot truncate dataset", table.path);
}

// ---------------------------------------------------------------------------------------------
// Groups and attributes

Handle create_group(hid_t file, const std::string& path) {
    Handle properties(check(H5Pcreate(H5P_GROUP_CREATE), file, "cannot create group", path));
    check(H5Pset_obj_track_times(properties, false), file, "cannot create group", path);
    return Handle(
        check(H5Gcreate2(file, path.c_str(), H5P_DEFAULT, properties, H5P_DEFAULT), file, "cannot create group", path));
}

Handle open_group(hid_t file, const std::string& path) {
    return Handle(check(H5Gopen2(file, path.c_str(), H5P_DEFAULT), file, "cannot open group", path));
}

std::string attribute_path(const std::string& object, const char* name) {
    return object + (object == "/" ? "" : "/") + "@" + name;
}

Handle utf8_string_type(hid_t near) {
    Handle type(check(H5Tcopy(H5T_C_S1), near, "cannot create", "a string type"));
    check(H5Tset_size(type, H5T_VARIABLE), near, "cannot create", "a string type");
    check(H5Tset_cset(type, H5T_CSET_UTF8), near, "cannot create", "a string type");
    return type;
}

void write_attribute(hid_t object, const std::string& object_path, const char* name,
                     hid_t file_type, hid_t memory_type, hid_t space, const void* value) {
    const std::string path = attribute_path(object_path, name);
    Handle attribute(check(H5Acreate2(object, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT), object,
                           "cannot create attribute", path));
    check(H5Awrite(attribute, memory_type, value), object, "cannot write attribute", path);
}

void write_string_attribute(hid_t object, const std::string& object_path, const char* name,
                            const std::string& value) {
    Handle type = utf8_string_type(object);
    Handle space(check(H5Screate(H5S_SCALAR), object, "cannot create attribute", name));
    const char* text = value.c_str();
    write_attribute(object, object_path, name, type, type, space, &text);
}

void write_string_list_attribute(hid_t object, const std::string& object_path, const char* name,
                                 const std::vector<std::string>& values) {
    Handle type = utf8_string_type(object);
    const hsize_t count = values.size();
    Handle space(check(H5Screate_simple(1, &count, nullptr), object, "cannot create attribute", name));
    std::vector<const char*> texts;
    for (const std::string& value : values) texts.push_back(value.c_str());
    write_attribute(object, object_path, name, type, type, space, texts.data());
}

Handle open_attribute(hid_t object, const std::string& object_path, const char* name) {
    return Handle(
        check(H5Aopen(object, name, H5P_DEFAULT), object, "cannot open attribute", attribute_path(object_path, name)));
}

std::vector<std::string> read_strings(hid_t object, const std::string& object_path,
                                      const char* name) {
    const std::string path = attribute_path(object_path, name);
    Handle attribute = open_attribute(object, object_path, name);
    Handle stored_type(check(H5Aget_type(attribute), object, "cannot read attribute", path));
    Handle space(check(H5Aget_space(attribute), object, "cannot read attribute", path));
    const hssize_t count = check(H5Sget_simple_extent_npoints(space), object,
                                 "cannot read attribute", path);
    if (H5Tget_class(stored_type) != H5T_STRING)
        throw std::runtime_error("run file " + file_name_of(object) + ": attribute " + path +
                                 " is not a string");
    std::vector<std::string> values;
    if (H5Tis_variable_str(stored_type) > 0) {
        Handle memory_type = utf8_string_type(object);
        std::vector<char*> texts(static_cast<std::size_t>(count), nullptr);
        check(H5Aread(attribute, memory_type, texts.data()), object, "cannot read attribute",
              path);
        for (char* text : texts) {
            values.emplace_back(text ? text : "");
            H5free_memory(text);
        }
    } else {
        const std::size_t size = H5Tget_size(stored_type);
        std::vector<char> buffer(size * static_cast<std::size_t>(count));
        check(H5Aread(attribute, stored_type, buffer.data()), object, "cannot read attribute",
              path);
        for (hssize_t k = 0; k < count; ++k) {
            const char* text = buffer.data() + static_cast<std::size_t>(k) * size;
            values.emplace_back(text, std::find(text, text + size, '\0'));
        }
    }
    return values;
}

std::string read_string_attribute(hid_t object, const std::string& object_path,
                                  const char* name) {
    std::vector<std::string> values = read_strings(object, object_path, name);
    if (values.size() != 1)
        throw std::runtime_error("run file " + file_name_of(object) + ": attribute " +
                                 attribute_path(object_path, name) + " is not a single string");
    return values.front();
}

// ---------------------------------------------------------------------------------------------
// The layout's names

std::string snapshot_path(std::int64_t index) {
    char name[32];
    std::snprintf(name, sizeof name, "%0*lld", kSnapshotNameDigits,
                  static_cast<long long>(index));
    return kSnapshotsGroup + "/" + name;
}

std::string column_path(const std::string& column) { return kTimeseriesGroup + "/" + column; }

std::vector<std::int64_t> snapshot_indices(hid_t file) {
    Handle group = open_group(file, kSnapshotsGroup);
    std::vector<std::string> names;
    auto collect = [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
        static_cast<std::vector<std::string>*>(out)->emplace_back(name);
        return 0;
    };
    check(H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect, &names), file,
          "cannot list", kSnapshotsGroup);
    std::vector<std::int64_t> indices;
    for (const std::string& name : names) {
        std::int64_t index = -1;
        const auto [end, error] = std::from_chars(name.data(), name.data() + name.size(), index);
        if (error != std::errc() || end != name.data() + name.size() || index < 0)
            throw std::runtime_error("run file " + file_name_of(file) + ": unexpected object " +
                                     kSnapshotsGroup + "/" + name);
        indices.push_back(index);
    }
    std::sort(indices.begin(), indices.end());
    return indices;
}

std::int64_t snapshot_group_count(hid_t file) {
    Handle group = open_group(file, kSnapshotsGroup);
    H5G_info_t info{};
    check(H5Gget_info(group, &info), file, "cannot count the groups in", kSnapshotsGroup);
    return static_cast<std::int64_t>(info.nlinks);
}

}  // namespace silo::run_file_internal
