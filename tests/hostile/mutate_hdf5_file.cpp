// mutate_hdf5_file FILE MUTATION [PATH [NAME]]: rewrites one object of a valid run.h5
// (engine/io/run_file.hpp) or analysis file (analysis.h5, field_bins.h5, cg_fields.h5) the way a
// damaged or hostile file would have it, for the hostile-input table (cases.txt). Of a run.h5:
//   position_columns  /snapshots/000000/position as n x 3000 doubles
//   id_short          /snapshots/000000/id one row shorter than the other tables
//   rows_huge         /snapshots/000000/velocity declaring 10^12 rows (chunked, never written)
//   contact_index     /snapshots/000000/contacts: one contact whose partner is past the particles
//   time_array        the attribute 'time' of /snapshots/000000 as 1000 doubles
//   exits_time_2d     /exits/time as n x 2 doubles
//   id_strings        /snapshots/000000/id as fixed-length strings
// Of any file, the dataset PATH (or the attribute NAME of the object PATH):
//   drop PATH         removed
//   huge PATH         a list declaring 2^40 values of its class (chunked, never written: the file stays small)
//   rank PATH         n x 2 doubles, n its first extent
//   short PATH        one row shorter, of its own element type
//   strings PATH      fixed-length strings of its extent
//   nan PATH          its extent, every value NaN
//   nan_at PATH ROW   the last column of row ROW NaN, every other value as it was
//   inf_at PATH ROW   the same with +infinity
//   attr_array PATH NAME  the attribute as 1000 doubles
//   attr_nan PATH NAME    the attribute as one NaN
//   truncate          the file cut to half its size (as a full disk or an interrupted copy leaves it)
// Exit code 0 when done, 1 on any HDF5 failure or an unknown mutation.
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace {

const std::string kSnap = "/snapshots/000000";

std::vector<hsize_t> dims_of(hid_t file, const std::string& path) {
    const hid_t set = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
    if (set < 0) return {};
    const hid_t space = H5Dget_space(set);
    std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(0, H5Sget_simple_extent_ndims(space))));
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    H5Sclose(space);
    H5Dclose(set);
    return dims;
}

bool is_integer(hid_t file, const std::string& path) {
    const hid_t set = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
    if (set < 0) return false;
    const hid_t type = H5Dget_type(set);
    const bool integer = H5Tget_class(type) == H5T_INTEGER;
    H5Tclose(type);
    H5Dclose(set);
    return integer;
}

hsize_t rows_of(hid_t file, const std::string& path) {
    const hid_t set = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
    if (set < 0) return 0;
    const hid_t space = H5Dget_space(set);
    hsize_t dims[H5S_MAX_RANK] = {};
    H5Sget_simple_extent_dims(space, dims, nullptr);
    H5Sclose(space);
    H5Dclose(set);
    return dims[0];
}

// Replaces `path` by a dataset of `type` with the given dims, filled with `value` (bytes of one
// element repeated) unless `chunked_unwritten`.
bool replace(hid_t file, const std::string& path, hid_t type, std::vector<hsize_t> dims, double value,
             bool chunked_unwritten = false) {
    if (H5Lexists(file, path.c_str(), H5P_DEFAULT) > 0 && H5Ldelete(file, path.c_str(), H5P_DEFAULT) < 0) return false;
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
    if (chunked_unwritten) {
        std::vector<hsize_t> chunk(dims.size(), 1);
        chunk[0] = 1024;
        for (std::size_t k = 1; k < dims.size(); ++k) chunk[k] = dims[k];
        H5Pset_chunk(plist, static_cast<int>(chunk.size()), chunk.data());
    }
    const hid_t set = H5Dcreate2(file, path.c_str(), type, space, H5P_DEFAULT, plist, H5P_DEFAULT);
    bool ok = set >= 0;
    if (ok && !chunked_unwritten && H5Tget_class(type) != H5T_STRING) {
        hsize_t n = 1;
        for (hsize_t d : dims) n *= d;
        std::vector<double> data(n, value);
        ok = H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0;
    } else if (ok && H5Tget_class(type) == H5T_STRING) {
        hsize_t n = 1;
        for (hsize_t d : dims) n *= d;
        std::vector<char> data(n * H5Tget_size(type), 'x');
        ok = H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0;
    }
    if (set >= 0) H5Dclose(set);
    H5Pclose(plist);
    H5Sclose(space);
    return ok;
}

// Replaces the attribute `name` of the object `path` by `n` doubles of `value` (n = 1: a scalar).
bool replace_attribute(hid_t file, const std::string& path, const char* name, hsize_t n, double value) {
    const hid_t object = H5Oopen(file, path.c_str(), H5P_DEFAULT);
    if (object < 0) return false;
    H5Adelete(object, name);
    const hid_t space = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
    const hid_t attribute = H5Acreate2(object, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<double> values(n, value);
    const bool ok = attribute >= 0 && H5Awrite(attribute, H5T_NATIVE_DOUBLE, values.data()) >= 0;
    if (attribute >= 0) H5Aclose(attribute);
    H5Sclose(space);
    H5Oclose(object);
    return ok;
}

bool time_array(hid_t file) { return replace_attribute(file, kSnap, "time", 1000, 0.25); }

// The last column of row `row` of the floating-point dataset `path` set to `value` in place.
bool set_in_row(hid_t file, const std::string& path, const char* row_text, double value) {
    const std::vector<hsize_t> dims = dims_of(file, path);
    const hsize_t row = std::strtoull(row_text, nullptr, 10);
    if (dims.empty() || row >= dims[0]) return false;
    hsize_t n = 1;
    for (hsize_t d : dims) n *= d;
    const hsize_t columns = n / dims[0];
    std::vector<double> data(n);
    const hid_t set = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
    bool ok = set >= 0 && H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0;
    data[row * columns + columns - 1] = value;
    ok = ok && H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0;
    if (set >= 0) H5Dclose(set);
    return ok;
}

// The mutations of any file's dataset `path` (or attribute `name` of it).
bool mutate_object(hid_t file, const std::string& mutation, const std::string& path, const char* name) {
    std::vector<hsize_t> dims = dims_of(file, path);
    if (mutation == "attr_array") return replace_attribute(file, path, name, 1000, 0.25);
    if (mutation == "attr_nan") return replace_attribute(file, path, name, 1, std::nan(""));
    if (mutation == "drop") return H5Ldelete(file, path.c_str(), H5P_DEFAULT) >= 0;
    if (mutation == "nan_at") return set_in_row(file, path, name, std::nan(""));
    if (mutation == "inf_at") return set_in_row(file, path, name, INFINITY);
    if (mutation == "huge")
        return replace(file, path, is_integer(file, path) ? H5T_STD_I64LE : H5T_IEEE_F64LE, {1ull << 40}, 0,
                       /*chunked_unwritten=*/true);
    if (dims.empty()) return false;
    if (mutation == "rank") return replace(file, path, H5T_IEEE_F64LE, {dims[0], 2}, 0.1);
    if (mutation == "nan") return replace(file, path, H5T_IEEE_F64LE, dims, std::nan(""));
    if (mutation == "short") {
        if (dims[0] == 0) return false;
        --dims[0];
        return replace(file, path, is_integer(file, path) ? H5T_STD_I64LE : H5T_IEEE_F64LE, dims, 1);
    }
    if (mutation == "strings") {
        const hid_t type = H5Tcopy(H5T_C_S1);
        H5Tset_size(type, 8);
        const bool ok = replace(file, path, type, dims, 0);
        H5Tclose(type);
        return ok;
    }
    return false;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3 || argc > 5) {
        std::fprintf(stderr, "usage: mutate_hdf5_file FILE MUTATION [PATH [NAME]]\n");
        return 1;
    }
    const std::string mutation = argv[2];
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // a probe of a group as a dataset is expected to fail
    if (mutation == "truncate") {
        std::error_code error;
        std::filesystem::resize_file(argv[1], std::filesystem::file_size(argv[1], error) / 2, error);
        return error ? 1 : 0;
    }
    const hid_t file = H5Fopen(argv[1], H5F_ACC_RDWR, H5P_DEFAULT);
    if (file < 0) return 1;
    const hsize_t n = rows_of(file, kSnap + "/id");
    const hsize_t exits = rows_of(file, "/exits/particle");
    bool ok = false;
    if (argc >= 4)
        ok = mutate_object(file, mutation, argv[3], argc == 5 ? argv[4] : "");
    else if (mutation == "position_columns")
        ok = replace(file, kSnap + "/position", H5T_IEEE_F64LE, {n, 3000}, 0.01);
    else if (mutation == "id_short")
        ok = n > 1 && replace(file, kSnap + "/id", H5T_STD_I64LE, {n - 1}, 1);
    else if (mutation == "rows_huge")
        ok = replace(file, kSnap + "/velocity", H5T_IEEE_F64LE, {1000000000000ull, 3}, 0, /*chunked_unwritten=*/true);
    else if (mutation == "contact_index")  // one contact, its partner past the particles
        ok = replace(file, kSnap + "/contacts/i", H5T_STD_I32LE, {1}, 0) &&
             replace(file, kSnap + "/contacts/j", H5T_STD_I32LE, {1}, static_cast<double>(n + 5)) &&
             replace(file, kSnap + "/contacts/point", H5T_IEEE_F64LE, {1, 3}, 0) &&
             replace(file, kSnap + "/contacts/force", H5T_IEEE_F64LE, {1, 3}, 1);
    else if (mutation == "time_array")
        ok = time_array(file);
    else if (mutation == "exits_time_2d")
        ok = replace(file, "/exits/time", H5T_IEEE_F64LE, {exits, 2}, 0.1);
    else if (mutation == "id_strings") {
        const hid_t type = H5Tcopy(H5T_C_S1);
        H5Tset_size(type, 8);
        ok = replace(file, kSnap + "/id", type, {n}, 0);
        H5Tclose(type);
    }
    H5Fclose(file);
    if (!ok) std::fprintf(stderr, "mutate_hdf5_file: %s failed on %s\n", argv[2], argv[1]);
    return ok ? 0 : 1;
}
