// A CgAverager's state as bytes: see field_sums_bytes.hpp.
#include "analysis/field_sums_bytes.hpp"

#include <vector>

namespace silo::analysis {

namespace {

template <class M>
void put_by_component(ByteWriter& w, const std::vector<M>& v) {
    std::vector<double> component(v.size());
    for (int k = 0; k < M::SizeAtCompileTime; ++k) {
        for (std::size_t n = 0; n < v.size(); ++n) component[n] = v[n].data()[k];
        w.shuffled(component);
    }
}

template <class M>
void get_by_component(ByteReader& r, std::vector<M>& v) {
    std::vector<double> component;
    for (int k = 0; k < M::SizeAtCompileTime; ++k) {
        r.shuffled(component);
        if (component.size() != v.size()) r.fail("holds field sums of another grid");
        for (std::size_t n = 0; n < v.size(); ++n) v[n].data()[k] = component[n];
    }
}

template <class M>
void get_node_major(ByteReader& r, std::vector<M>& v) {
    std::vector<double> d;
    r.shuffled(d);
    if (d.size() != v.size() * M::SizeAtCompileTime) r.fail("holds field sums of another grid");
    for (std::size_t n = 0; n < v.size(); ++n)
        for (int k = 0; k < M::SizeAtCompileTime; ++k) v[n].data()[k] = d[n * M::SizeAtCompileTime + k];
}

template <class M>
void get_vectors(ByteReader& r, std::vector<M>& v, SumsLayout layout) {
    if (layout == SumsLayout::by_component)
        get_by_component(r, v);
    else
        get_node_major(r, v);
}

}  // namespace

void put_field_sums(ByteWriter& w, const CgAverager& a) {
    const CgFields& f = a.sums();
    w.pod(f.snapshot_count);
    w.pod(f.time_first);
    w.pod(f.time_last);
    w.pod(a.time_sum());
    w.shuffled(f.number_density);
    w.shuffled(f.packing_fraction);
    w.shuffled(f.density);
    put_by_component(w, f.momentum);
    put_by_component(w, f.momentum_flux);
    put_by_component(w, f.orientation_sum);
    put_by_component(w, f.contact_stress);
}

void get_field_sums(ByteReader& r, CgAverager& a, SumsLayout layout) {
    CgFields f = a.sums();  // the grid and sizes
    double time_sum = 0.0;
    r.pod(f.snapshot_count);
    r.pod(f.time_first);
    r.pod(f.time_last);
    r.pod(time_sum);
    const std::size_t n = f.packing_fraction.size();
    for (std::vector<double>* v : {&f.number_density, &f.packing_fraction, &f.density}) {
        r.shuffled(*v);
        if (v->size() != n) r.fail("holds field sums of another grid");
    }
    get_vectors(r, f.momentum, layout);
    get_vectors(r, f.momentum_flux, layout);
    get_vectors(r, f.orientation_sum, layout);
    get_vectors(r, f.contact_stress, layout);
    a.restore(std::move(f), time_sum);
}

}  // namespace silo::analysis
