#pragma once
// A CgAverager's state (its counters, times and additive sums) as bytes, for the in-run
// analysis's checkpoint state and its closed sums' files, and back.
//
// Two layouts of the vectors and tensors, each byte-shuffled (engine/io/byte_stream.hpp):
//  - by component (written now): every component over all nodes, one array after another. Each
//    is a smooth map, and the equal halves of the symmetric tensors (momentum flux, orientation)
//    are whole arrays that zstd finds again: a window of the paper's 40 x 120 grid compresses to
//    about 0.53 MB instead of 0.72 MB;
//  - node major: each node's components together, as the in-run states before version 3 stored
//    them (read only).

#include "analysis/coarse_graining.hpp"
#include "engine/io/byte_stream.hpp"

namespace silo::analysis {

enum class SumsLayout { node_major, by_component };

void put_field_sums(ByteWriter& w, const CgAverager& a);
// Fails the reader for sums of another grid than a's.
void get_field_sums(ByteReader& r, CgAverager& a, SumsLayout layout = SumsLayout::by_component);

}  // namespace silo::analysis
