// What every reader of an HDF5 file checks before it sizes a buffer (docs/security.md, "What
// comes back from disk"): the file's name for the message, the stored extent and element class
// of a dataset, and how much a dataset of this file can decode to at most. Shared by the run
// file's reader here and the readers of the analysis files (analysis/hdf5_helpers.hpp).
#pragma once

#include <hdf5.h>

#include <string>
#include <vector>

namespace silo::hdf5 {

// The name of the file that `object` belongs to ("?" if HDF5 cannot tell).
std::string file_name_of(hid_t object);

// The path of `object` inside its file ("/" for the file itself, "?" if HDF5 cannot tell).
std::string object_path_of(hid_t object);

// A dataset's extent and element class as stored; rank -1 when HDF5 cannot read them.
struct StoredShape {
    int rank = -1;
    std::vector<hsize_t> dims;
    H5T_class_t element = H5T_NO_CLASS;

    long double values() const;
    // "3 x 4", "a scalar".
    std::string text() const;
};
StoredShape stored_shape(hid_t dataset);

// "3 x 4" for dims {3, 4}, "a scalar" for none.
std::string shape_text(const std::vector<hsize_t>& dims);

// The most bytes one dataset of the file that `object` belongs to can decode to: deflate packs at
// most about 1032:1, so no dataset decodes to more than ~1100 times the file's size, plus 1 MiB
// for what is not compressed. Chunks never written read as fill values, so without this bound a
// file of a few kB may declare terabytes. Also the bound on all of a file's datasets together.
long double decodable_bytes(hid_t object);

}  // namespace silo::hdf5
