// Assertions over the rows of a validation check (validation/check_row.hpp): the tests run the
// checks that `silo selftest` runs and assert on the same rows.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "validation/check_row.hpp"

namespace silo::test {

// Prints the rows as the self-test's table and fails on every row that fails.
inline void expect_all_pass(const validation::Rows& rows) {
    std::printf("%s", validation::format_table(rows).c_str());
    ASSERT_FALSE(rows.empty());
    for (const validation::CheckRow& r : rows)
        EXPECT_TRUE(r.pass()) << r.check << ": expected " << r.expected << ", measured " << r.measured
                              << ", tolerance " << r.tolerance_text() << (r.note.empty() ? "" : " (" + r.note + ")");
}

// The rows whose check name contains `part` exist and every one of them fails (printed).
inline void expect_fail(const validation::Rows& rows, const std::string& part) {
    validation::Rows matched;
    for (const validation::CheckRow& r : rows) {
        if (r.check.find(part) == std::string::npos) continue;
        matched.push_back(r);
        EXPECT_FALSE(r.pass()) << r.check << " passed: expected " << r.expected << ", measured " << r.measured;
        EXPECT_EQ(r.status(), "FAIL") << r.check;
    }
    std::printf("%s", validation::format_table(matched).c_str());
    EXPECT_FALSE(matched.empty()) << "no row named '" << part << "'";
}

}  // namespace silo::test
