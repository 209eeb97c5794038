// The persistent kernel's division-free grid-stride walk visits exactly the cells t = first,
// first + stride, ... with row t % n and column t / n.
#include <gtest/gtest.h>

#include <random>

#include "engine/cuda/column_cursor.hpp"

TEST(ColumnCursor, VisitsTheSameCellsAsDividingEachIndex) {
    std::mt19937 rng(7);
    for (int trial = 0; trial < 2000; ++trial) {
        const int n = 1 + static_cast<int>(rng() % 20000);
        const long long stride = 1 + static_cast<long long>(rng() % 70000);
        const long long first = static_cast<long long>(rng() % stride);
        const long long cells = static_cast<long long>(n) * (1 + rng() % 40);
        silo::ColumnCursor c = silo::column_cursor(first, stride, n);
        for (long long t = first; t < cells; t += stride, silo::advance(c)) {
            ASSERT_EQ(c.i, t % n) << "n " << n << " stride " << stride << " t " << t;
            ASSERT_EQ(c.column, t / n) << "n " << n << " stride " << stride << " t " << t;
        }
        // The walk ends where the index does: the first column past the table.
        ASSERT_GE(static_cast<long long>(c.column) * n + c.i, cells);
    }
}
