#include "engine/io/hdf5_shape.hpp"

#include "engine/io/hdf5_handle.hpp"

namespace silo::hdf5 {

std::string file_name_of(hid_t object) {
    const ssize_t length = H5Fget_name(object, nullptr, 0);
    if (length <= 0) return "?";
    std::string name(static_cast<std::size_t>(length) + 1, '\0');
    H5Fget_name(object, name.data(), name.size());
    name.resize(static_cast<std::size_t>(length));
    return name;
}

std::string object_path_of(hid_t object) {
    const ssize_t length = H5Iget_name(object, nullptr, 0);
    if (length <= 0) return "?";
    std::string name(static_cast<std::size_t>(length) + 1, '\0');
    H5Iget_name(object, name.data(), name.size());
    name.resize(static_cast<std::size_t>(length));
    return name;
}

long double StoredShape::values() const {
    long double n = 1;
    for (const hsize_t d : dims) n *= static_cast<long double>(d);
    return n;
}

std::string StoredShape::text() const { return rank < 0 ? "unreadable" : shape_text(dims); }

std::string shape_text(const std::vector<hsize_t>& dims) {
    std::string text;
    for (std::size_t k = 0; k < dims.size(); ++k) text += (k ? " x " : "") + std::to_string(dims[k]);
    return dims.empty() ? "a scalar" : text;
}

StoredShape stored_shape(hid_t dataset) {
    StoredShape shape;
    const Handle space(H5Dget_space(dataset));
    const Handle type(H5Dget_type(dataset));
    if (!space.valid() || !type.valid()) return shape;
    const int rank = H5Sget_simple_extent_ndims(space);
    if (rank < 0 || rank > H5S_MAX_RANK) return shape;
    shape.dims.resize(static_cast<std::size_t>(rank));
    if (rank > 0 && H5Sget_simple_extent_dims(space, shape.dims.data(), nullptr) < 0) return shape;
    shape.rank = rank;
    shape.element = H5Tget_class(type);
    return shape;
}

long double decodable_bytes(hid_t object) {
    hsize_t file_bytes = 0;
    const Handle file(H5Iget_file_id(object));
    if (!file.valid() || H5Fget_filesize(file, &file_bytes) < 0) file_bytes = 0;
    return 1100.0L * static_cast<long double>(file_bytes) + (1 << 20);
}

}  // namespace silo::hdf5
