// A fresh directory for one test, unique even across parallel ctest processes (mkdtemp), removed
// with everything in it at the end; kept when the test failed (for a look) or when
// SILO_KEEP_TEST_DIRS is set, and the path is then printed.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

namespace silo::test {

class TempDir {
public:
    explicit TempDir(const std::string& prefix = "silo_test") {
        std::string pattern = (std::filesystem::temp_directory_path() / (prefix + ".XXXXXX")).string();
        if (!::mkdtemp(pattern.data())) throw std::runtime_error("cannot create a temporary directory from " + pattern);
        path_ = pattern;
    }
    ~TempDir() {
        if (std::getenv("SILO_KEEP_TEST_DIRS") || ::testing::Test::HasFailure()) {
            std::printf("kept %s\n", path_.c_str());
            return;
        }
        std::error_code ignored;
        std::filesystem::remove_all(path_, ignored);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::filesystem::path& path() const { return path_; }
    std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
    // The path of `name` inside, as a string (what the engine's file APIs take).
    std::string sub(const std::string& name) const { return (path_ / name).string(); }

private:
    std::filesystem::path path_;
};

}  // namespace silo::test
