#include "analysis/hdf5_helpers.hpp"

#include <cmath>
#include <cstdio>

#include "engine/io/hdf5_shape.hpp"

namespace silo::analysis::hdf5 {

namespace {

const char* class_text(H5T_class_t element) {
    return element == H5T_FLOAT ? "floating-point numbers" : element == H5T_INTEGER ? "integers" : "no numbers";
}

}  // namespace

std::string where(hid_t loc, const char* kind, const std::string& name) {
    const std::string group = silo::hdf5::object_path_of(loc);
    return silo::hdf5::file_name_of(loc) + ": " + kind + " " + (group == "/" ? "" : group) + "/" + name;
}

Handle open_dataset(hid_t loc, const std::string& name) {
    if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) <= 0)
        throw std::runtime_error(where(loc, "dataset", name) + " is missing");
    return silo::hdf5::owned(H5Dopen2(loc, name.c_str(), H5P_DEFAULT),
                             where(loc, "dataset", name) + " cannot be opened (not a dataset, or a damaged file)");
}

Handle open_group(hid_t loc, const std::string& name) {
    if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) <= 0)
        throw std::runtime_error(where(loc, "group", name) + " is missing");
    return silo::hdf5::owned(H5Gopen2(loc, name.c_str(), H5P_DEFAULT),
                             where(loc, "group", name) + " cannot be opened (not a group, or a damaged file)");
}

void require_shape(hid_t set, hid_t loc, const std::string& name, const std::vector<hsize_t>& dims, bool floating,
                   std::size_t value_bytes) {
    const silo::hdf5::StoredShape stored = silo::hdf5::stored_shape(set);
    if (stored.rank < 0 || stored.dims != dims)
        throw std::runtime_error(where(loc, "dataset", name) + " is " + stored.text() + ", expected " +
                                 silo::hdf5::shape_text(dims));
    const H5T_class_t want = floating ? H5T_FLOAT : H5T_INTEGER;
    if (stored.element != want)
        throw std::runtime_error(where(loc, "dataset", name) + " holds " + class_text(stored.element) + ", expected " +
                                 class_text(want));
    if (stored.values() * static_cast<long double>(value_bytes) > silo::hdf5::decodable_bytes(loc))
        throw std::runtime_error(where(loc, "dataset", name) + " declares " + stored.text() +
                                 " values, more than this file can hold");
}

std::size_t series_length(hid_t loc, const std::string& name, bool floating, std::size_t value_bytes) {
    const Handle set = open_dataset(loc, name);
    const silo::hdf5::StoredShape stored = silo::hdf5::stored_shape(set);
    if (stored.rank != 1)
        throw std::runtime_error(where(loc, "dataset", name) + " is " + stored.text() + ", expected a list (n)");
    require_shape(set, loc, name, stored.dims, floating, value_bytes);
    return static_cast<std::size_t>(stored.dims[0]);
}

void require_finite(hid_t loc, const std::string& name, const std::vector<double>& values) {
    for (std::size_t k = 0; k < values.size(); ++k)
        if (!std::isfinite(values[k])) {
            char value[32];
            std::snprintf(value, sizeof value, "%g", values[k]);
            throw std::runtime_error(where(loc, "dataset", name) + " holds " + value + " at " + std::to_string(k) +
                                     ", expected finite numbers");
        }
}

double read_number(hid_t loc, const char* name) {
    if (H5Aexists(loc, name) <= 0) throw std::runtime_error(where(loc, "attribute", name) + " is missing");
    const Handle attr = silo::hdf5::owned(H5Aopen(loc, name, H5P_DEFAULT),
                                          where(loc, "attribute", name) + " cannot be opened (a damaged file)");
    const Handle space(H5Aget_space(attr));
    const Handle type(H5Aget_type(attr));
    const hssize_t points = space.valid() ? H5Sget_simple_extent_npoints(space) : -1;
    const H5T_class_t element = type.valid() ? H5Tget_class(type) : H5T_NO_CLASS;
    if (points != 1 || (element != H5T_FLOAT && element != H5T_INTEGER))
        throw std::runtime_error(where(loc, "attribute", name) + " holds " + std::to_string(points) + " values of " +
                                 class_text(element) + ", expected one number");
    double value = 0.0;
    if (H5Aread(attr, H5T_NATIVE_DOUBLE, &value) < 0)
        throw std::runtime_error(where(loc, "attribute", name) + " cannot be read (a damaged file)");
    if (!std::isfinite(value)) {
        char text[32];
        std::snprintf(text, sizeof text, "%g", value);
        throw std::runtime_error(where(loc, "attribute", name) + " is " + text + ", expected a finite number");
    }
    return value;
}

}  // namespace silo::analysis::hdf5
