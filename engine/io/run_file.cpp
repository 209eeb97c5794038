// The per-run HDF5 file and its XDMF sidecar; the layout is specified in run_file.hpp.
//
// Conventions of this file:
//  - Every HDF5 handle lives in a Hid, which closes it, so no early return or exception leaks one.
//  - Every public entry point silences HDF5's automatic error-stack printing for its duration
//    (QuietHdf5Errors) and every failing HDF5 call becomes a std::runtime_error naming the file,
//    the object and HDF5's own innermost message (check()).
//  - Datasets are addressed by absolute paths from the file id, so the path used for the call is
//    also the one quoted in an error message.
#include "engine/io/run_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "engine/version.hpp"

namespace silo {

static_assert(sizeof(hid_t) == sizeof(long long), "RunFileReader stores a hid_t as long long");
// Vec3 arrays are written and read as n x 3 doubles straight from the vector's storage.
static_assert(sizeof(Vec3) == 3 * sizeof(double) && std::is_trivially_copyable_v<Vec3> &&
              std::is_standard_layout_v<Vec3>);

namespace {

// HDF5 closes what is still open when the process exits. A file whose writes failed (disk
// full, quota) cannot be closed, and HDF5 1.10 then crashes in that exit handler, after the
// error was reported. Every handle here is closed by its owner, so the handler has nothing to
// do: it is switched off before the first HDF5 call (H5dont_atexit must precede H5open).
const bool kNoHdf5ExitHandler = [] {
    H5dont_atexit();
    return true;
}();

// 4096 rows: 32 KiB per chunk for a column of doubles, 96 KiB for an n x 3 table; large enough
// for deflate to work well, small enough that appending one time-series row stays cheap.
constexpr hsize_t kChunkRows = 4096;
constexpr unsigned kDeflateLevel = 4;
constexpr int kSnapshotNameDigits = 6;

// ---------------------------------------------------------------------------------------------
// Errors

// Keeps HDF5 from printing its error stack to stderr while we are inside the library; failures
// are reported as exceptions instead. Restores whatever handler was installed before, so that
// other HDF5 users in the process are unaffected (the handler is per thread in thread-safe builds).
class QuietHdf5Errors {
public:
    QuietHdf5Errors() {
        H5Eget_auto2(H5E_DEFAULT, &previous_func_, &previous_data_);
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    }
    ~QuietHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, previous_func_, previous_data_); }
    QuietHdf5Errors(const QuietHdf5Errors&) = delete;
    QuietHdf5Errors& operator=(const QuietHdf5Errors&) = delete;

private:
    H5E_auto2_t previous_func_ = nullptr;
    void* previous_data_ = nullptr;
};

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

std::string file_name_of(hid_t object) {
    const ssize_t length = H5Fget_name(object, nullptr, 0);
    if (length <= 0) return "?";
    std::string name(static_cast<std::size_t>(length) + 1, '\0');
    H5Fget_name(object, name.data(), name.size());
    name.resize(static_cast<std::size_t>(length));
    return name;
}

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

// HDF5 calls signal failure with a negative hid_t, herr_t or htri_t.
template <class Result>
Result check(Result result, hid_t near, const char* action, const std::string& object) {
    if (result < 0) fail(near, action, object);
    return result;
}

// ---------------------------------------------------------------------------------------------
// Handles

// Owns one HDF5 identifier of any kind and closes it with the matching H5?close.
class Hid {
public:
    Hid() = default;
    explicit Hid(hid_t id) : id_(id) {}
    Hid(Hid&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
    Hid& operator=(Hid&& other) noexcept {
        if (this != &other) {
            reset();
            id_ = std::exchange(other.id_, H5I_INVALID_HID);
        }
        return *this;
    }
    Hid(const Hid&) = delete;
    Hid& operator=(const Hid&) = delete;
    ~Hid() { reset(); }

    operator hid_t() const { return id_; }  // NOLINT: pass straight to the C API
    bool valid() const { return id_ >= 0; }

    void reset() {
        if (id_ < 0) return;
        switch (H5Iget_type(id_)) {
            case H5I_FILE: H5Fclose(id_); break;
            case H5I_GROUP: H5Gclose(id_); break;
            case H5I_DATASET: H5Dclose(id_); break;
            case H5I_DATASPACE: H5Sclose(id_); break;
            case H5I_DATATYPE: H5Tclose(id_); break;
            case H5I_ATTR: H5Aclose(id_); break;
            case H5I_GENPROP_LST: H5Pclose(id_); break;
            default: H5Idec_ref(id_); break;
        }
        id_ = H5I_INVALID_HID;
    }

private:
    hid_t id_ = H5I_INVALID_HID;
};

// A dataset together with its path, for error messages.
struct Table {
    Hid id;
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
constexpr int table_rank = Element<T>::columns == 1 ? 1 : 2;

// A dataspace of `rows` rows of element type T.
template <class T>
Hid table_space(hid_t near, hsize_t rows, hsize_t max_rows, const std::string& path) {
    const hsize_t dims[2] = {rows, Element<T>::columns};
    const hsize_t max_dims[2] = {max_rows, Element<T>::columns};
    return Hid(check(H5Screate_simple(table_rank<T>, dims, max_dims), near,
                     "cannot create a dataspace for", path));
}

// ---------------------------------------------------------------------------------------------
// Datasets ("tables": one row per exit, time-series sample, particle or contact)

hsize_t row_count(const Table& table) {
    Hid space(check(H5Dget_space(table.id), table.id, "cannot get the extent of", table.path));
    hsize_t dims[2] = {0, 0};
    check(H5Sget_simple_extent_dims(space, dims, nullptr), table.id, "cannot get the extent of",
          table.path);
    return dims[0];
}

// Every table is chunked along its rows with an unlimited row count, shuffled and deflated:
// the growing ones need it to be extendible, and snapshot tables (written once, at their full
// size) share the code path and simply never grow.
template <class T>
Table create_table(hid_t file, const std::string& path, hsize_t rows) {
    Hid space = table_space<T>(file, rows, H5S_UNLIMITED, path);
    Hid properties(check(H5Pcreate(H5P_DATASET_CREATE), file, "cannot create", path));
    const hsize_t chunk_rows = rows == 0 ? kChunkRows : std::min(rows, kChunkRows);
    const hsize_t chunk[2] = {chunk_rows, Element<T>::columns};
    check(H5Pset_chunk(properties, table_rank<T>, chunk), file, "cannot chunk", path);
    check(H5Pset_shuffle(properties), file, "cannot set the shuffle filter on", path);
    check(H5Pset_deflate(properties, kDeflateLevel), file, "cannot set deflate on", path);
    // No time stamps in object headers: the same run then gives the same bytes.
    check(H5Pset_obj_track_times(properties, false), file, "cannot create", path);
    Hid dataset(check(H5Dcreate2(file, path.c_str(), Element<T>::file_type(), space, H5P_DEFAULT,
                                 properties, H5P_DEFAULT),
                      file, "cannot create dataset", path));
    return Table{std::move(dataset), path};
}

Table open_table(hid_t file, const std::string& path) {
    Hid dataset(check(H5Dopen2(file, path.c_str(), H5P_DEFAULT), file, "cannot open dataset",
                      path));
    return Table{std::move(dataset), path};
}

// Writes rows [first, first + count) of the table from `data`, which holds `count` rows.
template <class T>
void write_rows(const Table& table, hsize_t first, hsize_t count, const T* data) {
    if (count == 0) return;
    Hid file_space(check(H5Dget_space(table.id), table.id, "cannot write", table.path));
    const hsize_t start[2] = {first, 0};
    const hsize_t size[2] = {count, Element<T>::columns};
    check(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, size, nullptr),
          table.id, "cannot select rows of", table.path);
    Hid memory_space = table_space<T>(table.id, count, count, table.path);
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

void truncate_rows(const Table& table, hsize_t rows) {
    const hsize_t dims[2] = {rows, 3};  // the second entry is only read for n x 3 tables
    check(H5Dset_extent(table.id, dims), table.id, "cannot truncate dataset", table.path);
}

// A table written once at its full size (snapshot arrays).
template <class T>
void write_table(hid_t file, const std::string& path, const std::vector<T>& rows) {
    const Table table = create_table<T>(file, path, rows.size());
    write_rows(table, 0, rows.size(), rows.data());
}

template <class T>
std::vector<T> read_table(hid_t file, const std::string& path) {
    const Table table = open_table(file, path);
    std::vector<T> rows(row_count(table));
    if (rows.empty()) return rows;
    check(H5Dread(table.id, Element<T>::memory_type(), H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()),
          file, "cannot read dataset", path);
    return rows;
}

// ---------------------------------------------------------------------------------------------
// Groups and attributes

Hid create_group(hid_t file, const std::string& path) {
    Hid properties(check(H5Pcreate(H5P_GROUP_CREATE), file, "cannot create group", path));
    check(H5Pset_obj_track_times(properties, false), file, "cannot create group", path);
    return Hid(check(H5Gcreate2(file, path.c_str(), H5P_DEFAULT, properties, H5P_DEFAULT), file,
                     "cannot create group", path));
}

Hid open_group(hid_t file, const std::string& path) {
    return Hid(check(H5Gopen2(file, path.c_str(), H5P_DEFAULT), file, "cannot open group", path));
}

std::string attribute_path(const std::string& object, const char* name) {
    return object + (object == "/" ? "" : "/") + "@" + name;
}

// Variable-length UTF-8 strings: any length (a config is far larger than the 64 KiB an
// attribute could hold inline) and readable as plain str by h5py.
Hid utf8_string_type(hid_t near) {
    Hid type(check(H5Tcopy(H5T_C_S1), near, "cannot create", "a string type"));
    check(H5Tset_size(type, H5T_VARIABLE), near, "cannot create", "a string type");
    check(H5Tset_cset(type, H5T_CSET_UTF8), near, "cannot create", "a string type");
    return type;
}

void write_attribute(hid_t object, const std::string& object_path, const char* name,
                     hid_t file_type, hid_t memory_type, hid_t space, const void* value) {
    const std::string path = attribute_path(object_path, name);
    Hid attribute(check(H5Acreate2(object, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT),
                        object, "cannot create attribute", path));
    check(H5Awrite(attribute, memory_type, value), object, "cannot write attribute", path);
}

template <class T>
void write_scalar_attribute(hid_t object, const std::string& object_path, const char* name,
                            T value) {
    static_assert(Element<T>::columns == 1);
    Hid space(check(H5Screate(H5S_SCALAR), object, "cannot create attribute", name));
    write_attribute(object, object_path, name, Element<T>::file_type(), Element<T>::memory_type(),
                    space, &value);
}

void write_string_attribute(hid_t object, const std::string& object_path, const char* name,
                            const std::string& value) {
    Hid type = utf8_string_type(object);
    Hid space(check(H5Screate(H5S_SCALAR), object, "cannot create attribute", name));
    const char* text = value.c_str();
    write_attribute(object, object_path, name, type, type, space, &text);
}

void write_string_list_attribute(hid_t object, const std::string& object_path, const char* name,
                                 const std::vector<std::string>& values) {
    Hid type = utf8_string_type(object);
    const hsize_t count = values.size();
    Hid space(check(H5Screate_simple(1, &count, nullptr), object, "cannot create attribute",
                    name));
    std::vector<const char*> texts;
    for (const std::string& value : values) texts.push_back(value.c_str());
    write_attribute(object, object_path, name, type, type, space, texts.data());
}

Hid open_attribute(hid_t object, const std::string& object_path, const char* name) {
    return Hid(check(H5Aopen(object, name, H5P_DEFAULT), object, "cannot open attribute",
                     attribute_path(object_path, name)));
}

template <class T>
T read_scalar_attribute(hid_t object, const std::string& object_path, const char* name) {
    Hid attribute = open_attribute(object, object_path, name);
    T value{};
    check(H5Aread(attribute, Element<T>::memory_type(), &value), object,
          "cannot read attribute", attribute_path(object_path, name));
    return value;
}

// Reads a scalar or 1-D string attribute, whether stored variable-length (as we write it) or
// fixed-length (as other tools may).
std::vector<std::string> read_strings(hid_t object, const std::string& object_path,
                                      const char* name) {
    const std::string path = attribute_path(object_path, name);
    Hid attribute = open_attribute(object, object_path, name);
    Hid stored_type(check(H5Aget_type(attribute), object, "cannot read attribute", path));
    Hid space(check(H5Aget_space(attribute), object, "cannot read attribute", path));
    const hssize_t count = check(H5Sget_simple_extent_npoints(space), object,
                                 "cannot read attribute", path);
    if (H5Tget_class(stored_type) != H5T_STRING)
        throw std::runtime_error("run file " + file_name_of(object) + ": attribute " + path +
                                 " is not a string");
    std::vector<std::string> values;
    if (H5Tis_variable_str(stored_type) > 0) {
        Hid memory_type = utf8_string_type(object);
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

const std::string kParticleGroup = "/particle";
const std::string kExitsGroup = "/exits";
const std::string kTimeseriesGroup = "/timeseries";
const std::string kSnapshotsGroup = "/snapshots";
constexpr const char* kParticleAttributes[] = {"radius", "half_axis", "volume", "mass",
                                               "equivalent_diameter"};

std::string snapshot_path(std::int64_t index) {
    char name[32];
    std::snprintf(name, sizeof name, "%0*lld", kSnapshotNameDigits,
                  static_cast<long long>(index));
    return kSnapshotsGroup + "/" + name;
}

std::string column_path(const std::string& column) { return kTimeseriesGroup + "/" + column; }

// Indices of the snapshot groups present, parsed from their names (not assumed contiguous: a
// run killed mid-write may have left a partial group behind).
std::vector<std::int64_t> snapshot_indices(hid_t file) {
    Hid group = open_group(file, kSnapshotsGroup);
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
    Hid group = open_group(file, kSnapshotsGroup);
    H5G_info_t info{};
    check(H5Gget_info(group, &info), file, "cannot count the groups in", kSnapshotsGroup);
    return static_cast<std::int64_t>(info.nlinks);
}

void validate_columns(const std::vector<std::string>& columns) {
    if (columns.empty())
        throw std::invalid_argument("run file: at least one time-series column (time) is needed");
    std::set<std::string> seen;
    for (const std::string& column : columns) {
        if (column.empty() || column == "." || column.find('/') != std::string::npos)
            throw std::invalid_argument("run file: invalid time-series column name '" + column +
                                        "'");
        if (!seen.insert(column).second)
            throw std::invalid_argument("run file: duplicate time-series column '" + column + "'");
    }
}

void validate_snapshot(const Snapshot& s) {
    const std::size_t n = s.id.size();
    if (s.position.size() != n || s.velocity.size() != n || s.axis.size() != n ||
        s.angular_velocity.size() != n)
        throw std::invalid_argument("run file: snapshot arrays differ in length from id");
    const int particles = static_cast<int>(n);
    for (const ContactRecord& c : s.contacts)
        if (c.i < 0 || c.i >= particles || c.j >= particles)
            throw std::invalid_argument("run file: snapshot contact (" + std::to_string(c.i) +
                                        ", " + std::to_string(c.j) +
                                        ") refers to a particle outside the snapshot");
}

// Shortest text that reads back as the same double.
std::string exact_text(double value) {
    char text[32];
    const auto result = std::to_chars(text, text + sizeof text, value);
    return std::string(text, result.ptr);
}

std::string xml_escaped(const std::string& text) {
    std::string escaped;
    for (char c : text) {
        switch (c) {
            case '&': escaped += "&amp;"; break;
            case '<': escaped += "&lt;"; break;
            case '>': escaped += "&gt;"; break;
            case '"': escaped += "&quot;"; break;
            default: escaped += c;
        }
    }
    return escaped;
}

std::filesystem::path xdmf_path_for(const std::string& h5_path) {
    return std::filesystem::path(h5_path).replace_extension(".xdmf");
}

}  // namespace

// =============================================================================================
// RunFileWriter

namespace {

void write_root_attributes(hid_t file, const std::string& config_json) {
    write_string_attribute(file, "/", "config", config_json);
    write_string_attribute(file, "/", "silo_version", kSiloVersion);
}

void write_particle_group(hid_t file, const ParticleAttributes& particle) {
    Hid group = create_group(file, kParticleGroup);
    const double values[] = {particle.radius, particle.half_axis, particle.volume, particle.mass,
                             particle.equivalent_diameter};
    for (std::size_t k = 0; k < std::size(values); ++k)
        write_scalar_attribute(group, kParticleGroup, kParticleAttributes[k], values[k]);
}

}  // namespace

struct RunFileWriter::Impl {
    std::string path;
    Hid file;  // declared before the tables, so it is closed after them
    Table exit_particle, exit_time, exit_mass, exit_velocity;
    std::vector<std::string> column_names;
    std::vector<Table> columns;  // in column_names order
    std::int64_t snapshots = 0;

    void create_exit_tables() {
        create_group(file, kExitsGroup);
        exit_particle = create_table<std::int64_t>(file, kExitsGroup + "/particle", 0);
        exit_time = create_table<double>(file, kExitsGroup + "/time", 0);
        exit_mass = create_table<double>(file, kExitsGroup + "/mass", 0);
        exit_velocity = create_table<Vec3>(file, kExitsGroup + "/velocity", 0);
    }

    // The column order is kept in an attribute: HDF5 lists links by name, not by creation.
    void create_timeseries(const std::vector<std::string>& names) {
        Hid group = create_group(file, kTimeseriesGroup);
        write_string_list_attribute(group, kTimeseriesGroup, "columns", names);
        column_names = names;
        for (const std::string& name : names)
            columns.push_back(create_table<double>(file, column_path(name), 0));
    }

    void open_tables() {
        exit_particle = open_table(file, kExitsGroup + "/particle");
        exit_time = open_table(file, kExitsGroup + "/time");
        exit_mass = open_table(file, kExitsGroup + "/mass");
        exit_velocity = open_table(file, kExitsGroup + "/velocity");
        {
            Hid group = open_group(file, kTimeseriesGroup);
            column_names = read_strings(group, kTimeseriesGroup, "columns");
        }
        columns.clear();
        for (const std::string& name : column_names)
            columns.push_back(open_table(file, column_path(name)));
    }

    std::vector<const Table*> exit_tables() const {
        return {&exit_particle, &exit_time, &exit_mass, &exit_velocity};
    }
};

namespace {

// Cuts one table back to `keep` rows, refusing if it holds fewer (the checkpoint would then
// describe data this file never received).
void cut_back(const Table& table, std::int64_t keep, const std::string& file_path) {
    const hsize_t rows = row_count(table);
    if (static_cast<hsize_t>(keep) > rows)
        throw std::runtime_error("run file " + file_path + ": cannot resume at " +
                                 std::to_string(keep) + " rows of " + table.path + ", it holds " +
                                 std::to_string(rows));
    if (static_cast<hsize_t>(keep) < rows) truncate_rows(table, static_cast<hsize_t>(keep));
}

void delete_snapshots_from(hid_t file, std::int64_t keep, const std::string& file_path) {
    const std::vector<std::int64_t> indices = snapshot_indices(file);
    std::int64_t kept = 0;
    for (std::int64_t index : indices) {
        if (index < keep) {
            ++kept;
            continue;
        }
        const std::string path = snapshot_path(index);
        check(H5Ldelete(file, path.c_str(), H5P_DEFAULT), file, "cannot delete", path);
    }
    // The snapshots are numbered from 0 without gaps, so exactly `keep` must remain.
    if (kept != keep)
        throw std::runtime_error("run file " + file_path + ": cannot resume at " +
                                 std::to_string(keep) + " snapshots, it holds only " +
                                 std::to_string(kept) + " of them");
}

void write_snapshot_groups(hid_t file, const std::string& path, const Snapshot& s) {
    Hid group = create_group(file, path);
    write_scalar_attribute(group, path, "time", s.time);
    write_scalar_attribute(group, path, "step", s.step);
    write_table(file, path + "/id", s.id);
    write_table(file, path + "/position", s.position);
    write_table(file, path + "/velocity", s.velocity);
    write_table(file, path + "/axis", s.axis);
    write_table(file, path + "/angular_velocity", s.angular_velocity);

    const std::string contacts = path + "/contacts";
    create_group(file, contacts);
    std::vector<int> i, j;
    std::vector<Vec3> point, force;
    for (const ContactRecord& c : s.contacts) {
        i.push_back(c.i);
        j.push_back(c.j);
        point.push_back(c.point);
        force.push_back(c.force);
    }
    write_table(file, contacts + "/i", i);
    write_table(file, contacts + "/j", j);
    write_table(file, contacts + "/point", point);
    write_table(file, contacts + "/force", force);
}

}  // namespace

RunFileWriter::RunFileWriter(Impl* impl) : impl_(impl) {}
RunFileWriter::RunFileWriter(RunFileWriter&& other) noexcept
    : impl_(std::exchange(other.impl_, nullptr)) {}
RunFileWriter& RunFileWriter::operator=(RunFileWriter&& other) noexcept {
    if (this != &other) {
        QuietHdf5Errors quiet;
        delete impl_;
        impl_ = std::exchange(other.impl_, nullptr);
    }
    return *this;
}
RunFileWriter::~RunFileWriter() {
    QuietHdf5Errors quiet;
    delete impl_;  // closes every handle
}

RunFileWriter RunFileWriter::create(const std::string& path, const std::string& config_json,
                                    const ParticleAttributes& particle,
                                    const std::vector<std::string>& columns) {
    QuietHdf5Errors quiet;
    validate_columns(columns);
    if (std::filesystem::exists(path))
        throw std::runtime_error("run file " + path +
                                 " already exists; finished results are never overwritten");
    auto impl = std::make_unique<Impl>();
    impl->path = path;
    // H5F_ACC_EXCL also guards against a file appearing since the check above.
    impl->file = Hid(check(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT), -1,
                           "cannot create run file", path));
    try {
        write_root_attributes(impl->file, config_json);
        write_particle_group(impl->file, particle);
        impl->create_exit_tables();
        impl->create_timeseries(columns);
        create_group(impl->file, kSnapshotsGroup);
        check(H5Fflush(impl->file, H5F_SCOPE_LOCAL), impl->file, "cannot flush", path);
    } catch (...) {
        impl.reset();  // close before removing the half-made file
        std::error_code ignored;
        std::filesystem::remove(path, ignored);
        throw;
    }
    return RunFileWriter(impl.release());
}

RunFileWriter RunFileWriter::reopen(const std::string& path, const RunFileExtent& keep) {
    QuietHdf5Errors quiet;
    if (keep.exits < 0 || keep.timeseries_rows < 0 || keep.snapshots < 0)
        throw std::invalid_argument("run file " + path + ": negative extent to resume at");
    if (!std::filesystem::exists(path))
        throw std::runtime_error("run file " + path + " does not exist; cannot resume it");
    auto impl = std::make_unique<Impl>();
    impl->path = path;
    impl->file = Hid(check(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), -1,
                           "cannot open run file", path));
    impl->open_tables();
    for (const Table* table : impl->exit_tables()) cut_back(*table, keep.exits, path);
    for (const Table& column : impl->columns) cut_back(column, keep.timeseries_rows, path);
    delete_snapshots_from(impl->file, keep.snapshots, path);
    impl->snapshots = keep.snapshots;
    check(H5Fflush(impl->file, H5F_SCOPE_LOCAL), impl->file, "cannot flush", path);
    return RunFileWriter(impl.release());
}

void RunFileWriter::append_exits(const std::vector<ExitRecord>& exits) {
    QuietHdf5Errors quiet;
    std::vector<std::int64_t> particle;
    std::vector<double> time, mass;
    std::vector<Vec3> velocity;
    for (const ExitRecord& e : exits) {
        particle.push_back(e.particle);
        time.push_back(e.time);
        mass.push_back(e.mass);
        velocity.push_back(e.velocity);
    }
    append_rows(impl_->exit_particle, particle);
    append_rows(impl_->exit_time, time);
    append_rows(impl_->exit_mass, mass);
    append_rows(impl_->exit_velocity, velocity);
}

void RunFileWriter::append_timeseries(const std::vector<double>& row) {
    QuietHdf5Errors quiet;
    if (row.size() != impl_->columns.size())
        throw std::invalid_argument("run file " + impl_->path + ": time-series row has " +
                                    std::to_string(row.size()) + " values for " +
                                    std::to_string(impl_->columns.size()) + " columns");
    for (std::size_t k = 0; k < row.size(); ++k) append_rows(impl_->columns[k], &row[k], 1);
}

void RunFileWriter::write_snapshot(const Snapshot& s) {
    QuietHdf5Errors quiet;
    validate_snapshot(s);
    const std::string path = snapshot_path(impl_->snapshots);
    try {
        write_snapshot_groups(impl_->file, path, s);
    } catch (...) {
        // Leave no partial snapshot behind, so the next one can take its number.
        if (H5Lexists(impl_->file, path.c_str(), H5P_DEFAULT) > 0)
            H5Ldelete(impl_->file, path.c_str(), H5P_DEFAULT);
        throw;
    }
    ++impl_->snapshots;
}

void RunFileWriter::flush() {
    QuietHdf5Errors quiet;
    check(H5Fflush(impl_->file, H5F_SCOPE_LOCAL), impl_->file, "cannot flush", impl_->path);
}

RunFileExtent RunFileWriter::extent() const {
    QuietHdf5Errors quiet;
    RunFileExtent e;
    e.exits = static_cast<std::int64_t>(row_count(impl_->exit_particle));
    e.timeseries_rows = static_cast<std::int64_t>(row_count(impl_->columns.front()));
    e.snapshots = impl_->snapshots;
    return e;
}

namespace {

// One Uniform grid of the temporal collection: the particles of one snapshot as unconnected
// points, their vectors and ids as point data.
void write_xdmf_grid(std::ostream& out, const std::string& h5_name, const std::string& group,
                     double time, std::int64_t particles) {
    const std::string n = std::to_string(particles);
    auto data_item = [&](const char* dataset, bool is_vector, bool is_integer) {
        out << "          <DataItem Dimensions=\"" << n << (is_vector ? " 3" : "")
            << "\" NumberType=\"" << (is_integer ? "Int" : "Float")
            << "\" Precision=\"8\" Format=\"HDF\">" << h5_name << ":" << group << "/" << dataset
            << "</DataItem>\n";
    };
    out << "      <Grid Name=\"" << group.substr(group.rfind('/') + 1)
        << "\" GridType=\"Uniform\">\n";
    out << "        <Time Value=\"" << exact_text(time) << "\"/>\n";
    out << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
        << "\" NodesPerElement=\"1\"/>\n";
    out << "        <Geometry GeometryType=\"XYZ\">\n";
    data_item("position", true, false);
    out << "        </Geometry>\n";
    for (const char* vector : {"velocity", "axis", "angular_velocity"}) {
        out << "        <Attribute Name=\"" << vector
            << "\" AttributeType=\"Vector\" Center=\"Node\">\n";
        data_item(vector, true, false);
        out << "        </Attribute>\n";
    }
    out << "        <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">\n";
    data_item("id", false, true);
    out << "        </Attribute>\n";
    out << "      </Grid>\n";
}

}  // namespace

void RunFileWriter::write_xdmf() const {
    QuietHdf5Errors quiet;
    const std::filesystem::path xdmf = xdmf_path_for(impl_->path);
    // The sidecar sits next to the h5 file and names it relatively, so the pair can be moved.
    const std::string h5_name = xml_escaped(std::filesystem::path(impl_->path).filename().string());

    std::ostringstream out;
    out << "<?xml version=\"1.0\" ?>\n"
        << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
        << "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
        << "  <Domain>\n"
        << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::int64_t k = 0; k < impl_->snapshots; ++k) {
        const std::string group = snapshot_path(k);
        Hid snapshot = open_group(impl_->file, group);
        const double time = read_scalar_attribute<double>(snapshot, group, "time");
        const auto particles =
            static_cast<std::int64_t>(row_count(open_table(impl_->file, group + "/id")));
        // An empty grid (everything has left the silo) makes XDMF readers fail; skip it.
        if (particles > 0) write_xdmf_grid(out, h5_name, group, time, particles);
    }
    out << "    </Grid>\n  </Domain>\n</Xdmf>\n";

    // Written aside and renamed over the old one, so a reader never sees half a sidecar.
    std::filesystem::path temporary = xdmf;
    temporary += ".tmp";
    {
        std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
        file << out.str();
        file.close();
        if (!file) {
            const std::string why = std::strerror(errno);
            std::error_code ignored;
            std::filesystem::remove(temporary, ignored);  // no half-written sidecar left behind
            throw std::runtime_error("run file " + impl_->path + ": cannot write " +
                                     temporary.string() + ": " + why);
        }
    }
    std::error_code error;
    std::filesystem::rename(temporary, xdmf, error);
    if (error) {
        std::filesystem::remove(temporary, error);
        throw std::runtime_error("run file " + impl_->path + ": cannot rename " +
                                 temporary.string() + " to " + xdmf.string());
    }
}

// =============================================================================================
// RunFileReader

RunFileReader::RunFileReader(const std::string& path) {
    QuietHdf5Errors quiet;
    file_ = check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), -1, "cannot open run file",
                  path);
}

RunFileReader::~RunFileReader() {
    QuietHdf5Errors quiet;
    if (file_ >= 0) H5Fclose(file_);
}

std::string RunFileReader::config_json() const {
    QuietHdf5Errors quiet;
    return read_string_attribute(file_, "/", "config");
}

ParticleAttributes RunFileReader::particle() const {
    QuietHdf5Errors quiet;
    Hid group = open_group(file_, kParticleGroup);
    auto read = [&](const char* name) {
        return read_scalar_attribute<double>(group, kParticleGroup, name);
    };
    return ParticleAttributes{read(kParticleAttributes[0]), read(kParticleAttributes[1]),
                              read(kParticleAttributes[2]), read(kParticleAttributes[3]),
                              read(kParticleAttributes[4])};
}

std::vector<ExitRecord> RunFileReader::exits() const {
    QuietHdf5Errors quiet;
    const auto particle = read_table<std::int64_t>(file_, kExitsGroup + "/particle");
    const auto time = read_table<double>(file_, kExitsGroup + "/time");
    const auto mass = read_table<double>(file_, kExitsGroup + "/mass");
    const auto velocity = read_table<Vec3>(file_, kExitsGroup + "/velocity");
    const std::size_t n = particle.size();
    if (time.size() != n || mass.size() != n || velocity.size() != n)
        throw std::runtime_error("run file " + file_name_of(file_) + ": the datasets of " +
                                 kExitsGroup + " differ in length");
    std::vector<ExitRecord> exits(n);
    for (std::size_t k = 0; k < n; ++k) exits[k] = {particle[k], time[k], mass[k], velocity[k]};
    return exits;
}

std::vector<std::string> RunFileReader::timeseries_columns() const {
    QuietHdf5Errors quiet;
    Hid group = open_group(file_, kTimeseriesGroup);
    return read_strings(group, kTimeseriesGroup, "columns");
}

std::vector<double> RunFileReader::timeseries(const std::string& column) const {
    const std::vector<std::string> columns = timeseries_columns();
    QuietHdf5Errors quiet;
    if (std::find(columns.begin(), columns.end(), column) == columns.end())
        throw std::runtime_error("run file " + file_name_of(file_) + ": no time-series column '" +
                                 column + "'");
    return read_table<double>(file_, column_path(column));
}

std::int64_t RunFileReader::snapshot_count() const {
    QuietHdf5Errors quiet;
    return snapshot_group_count(file_);
}

Snapshot RunFileReader::snapshot(std::int64_t index) const {
    const std::int64_t count = snapshot_count();
    QuietHdf5Errors quiet;
    if (index < 0 || index >= count)
        throw std::out_of_range("run file " + file_name_of(file_) + ": snapshot " +
                                std::to_string(index) + " does not exist (" +
                                std::to_string(count) + " snapshots)");
    const std::string path = snapshot_path(index);
    Snapshot s;
    {
        Hid group = open_group(file_, path);
        s.time = read_scalar_attribute<double>(group, path, "time");
        s.step = read_scalar_attribute<std::int64_t>(group, path, "step");
    }
    s.id = read_table<std::int64_t>(file_, path + "/id");
    s.position = read_table<Vec3>(file_, path + "/position");
    s.velocity = read_table<Vec3>(file_, path + "/velocity");
    s.axis = read_table<Vec3>(file_, path + "/axis");
    s.angular_velocity = read_table<Vec3>(file_, path + "/angular_velocity");

    const std::string contacts = path + "/contacts";
    const auto i = read_table<int>(file_, contacts + "/i");
    const auto j = read_table<int>(file_, contacts + "/j");
    const auto point = read_table<Vec3>(file_, contacts + "/point");
    const auto force = read_table<Vec3>(file_, contacts + "/force");
    if (j.size() != i.size() || point.size() != i.size() || force.size() != i.size())
        throw std::runtime_error("run file " + file_name_of(file_) + ": the datasets of " +
                                 contacts + " differ in length");
    s.contacts.resize(i.size());
    for (std::size_t k = 0; k < i.size(); ++k) s.contacts[k] = {i[k], j[k], point[k], force[k]};
    return s;
}

std::vector<double> RunFileReader::snapshot_times() const {
    const std::int64_t count = snapshot_count();
    QuietHdf5Errors quiet;
    std::vector<double> times;
    for (std::int64_t k = 0; k < count; ++k) {
        const std::string path = snapshot_path(k);
        Hid group = open_group(file_, path);
        times.push_back(read_scalar_attribute<double>(group, path, "time"));
    }
    return times;
}

}  // namespace silo
