// One dataset of doubles from an HDF5 file, whole, and the names of a file's datasets (tests
// comparing output files).
#pragma once

#include <hdf5.h>

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace silo::test {

inline std::vector<double> read_hdf5_doubles(const std::string& file, const std::string& dataset) {
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) throw std::runtime_error("cannot open " + file);
    const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
    if (d < 0) {
        H5Fclose(f);
        throw std::runtime_error("no dataset " + dataset + " in " + file);
    }
    const hid_t space = H5Dget_space(d);
    std::vector<double> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
    const herr_t status = out.empty() ? 0 : H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
    H5Sclose(space);
    H5Dclose(d);
    H5Fclose(f);
    if (status < 0) throw std::runtime_error("cannot read " + dataset + " in " + file);
    return out;
}

// The paths of every dataset in the file ("/frame_0000/velocity_z"), in name order.
inline std::set<std::string> hdf5_dataset_names(const std::string& file) {
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) throw std::runtime_error("cannot open " + file);
    std::set<std::string> names;
    const auto visit = [](hid_t group, const char* name, const H5L_info_t*, void* out) -> herr_t {
        const hid_t object = H5Oopen(group, name, H5P_DEFAULT);
        if (object < 0) return -1;
        if (H5Iget_type(object) == H5I_DATASET)
            static_cast<std::set<std::string>*>(out)->insert(std::string("/") + name);
        H5Oclose(object);
        return 0;
    };
    const herr_t status = H5Lvisit(f, H5_INDEX_NAME, H5_ITER_INC, visit, &names);
    H5Fclose(f);
    if (status < 0) throw std::runtime_error("cannot list the datasets of " + file);
    return names;
}

}  // namespace silo::test
