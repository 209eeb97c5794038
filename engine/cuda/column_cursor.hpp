// A grid-stride walk over the cells (i, column) of a table of n rows stored column by column
// (cell t = i + column * n), advanced by the grid's thread count without a division per step:
// the persistent kernel's contact pass (a 64-bit t % n and t / n per slot cost ~100
// instructions on the GPU). Plain host/device code, tested on the host.
#pragma once

#include "engine/physics/hd.hpp"

namespace silo {

struct ColumnCursor {
    int i = 0;       // row of the current cell
    int column = 0;  // its column
    int di = 0;      // the stride as whole columns (dcolumn) and a remainder (di)
    int dcolumn = 0;
    int n = 1;
};

// Starts at cell `first`, steps by `stride` cells (n > 0, first and stride >= 0).
SILO_HD ColumnCursor column_cursor(long long first, long long stride, int n) {
    ColumnCursor c;
    c.i = static_cast<int>(first % n);
    c.column = static_cast<int>(first / n);
    c.di = static_cast<int>(stride % n);
    c.dcolumn = static_cast<int>(stride / n);
    c.n = n;
    return c;
}

SILO_HD void advance(ColumnCursor& c) {
    c.i += c.di;
    c.column += c.dcolumn;
    if (c.i >= c.n) {
        c.i -= c.n;
        ++c.column;
    }
}

}  // namespace silo
