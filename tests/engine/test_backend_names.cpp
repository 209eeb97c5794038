// The backend chosen by name: the names allowed, and the one error that names a wrong value and
// what is allowed.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "engine/core/backend.hpp"

using namespace silo;

TEST(BackendNames, CpuAndCudaAreTheNames) {
    EXPECT_EQ(backend_names(), (std::vector<std::string>{"cpu", "cuda"}));
    EXPECT_NO_THROW(check_backend_name("cpu"));
    EXPECT_NO_THROW(check_backend_name("cuda"));
    EXPECT_EQ(make_backend("cpu", 1, 0)->name(), "cpu");
}

TEST(BackendNames, AnotherNameIsRefusedNamingTheValueAndTheNamesAllowed) {
    for (const std::string bad : {"gpu", "CPU", ""}) {
        try {
            make_backend(bad, 1, 0);
            FAIL() << "accepted '" << bad << "'";
        } catch (const std::invalid_argument& e) {
            EXPECT_EQ(std::string(e.what()), "backend '" + bad + "' is not one of cpu, cuda");
        }
    }
}
