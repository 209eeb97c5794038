// Random mutations of a valid run config and of a valid campaign file, fed to the parsers that
// `silo simulate` and `silo campaign init` use (in-process, thousands of them) and to the `silo`
// binary itself (a few hundred): each must be accepted or refused as bad input (ConfigError /
// CampaignError in-process, exit code 0 or 2 for the binary); anything else, a crash above all,
// fails. The seed is fixed, so a failure repeats; the time is bounded.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "campaign/campaign_file.hpp"
#include "engine/core/config.hpp"
#include "engine/core/memory_estimate.hpp"
#include "engine/protocols/initial_state.hpp"
#include "tests/common/child_runs.hpp"
#include "tests/common/temp_dir.hpp"

namespace {

using silo::test::TempDir;
namespace fs = std::filesystem;

const std::string kConfig = R"({"name": "fuzz", "protocol": "fill", "seed": 2,
 "particles": {"shape": "sphere", "diameter": 0.0099, "count": 60, "density": 620},
 "silo": {"diameter": 0.05, "orifice_diameter": 0.03, "rotation_hz": 0.5},
 "contact": {"restitution": 0.9, "friction": 0.5},
 "time": {"dt": 1e-5, "max_time": 0.01, "snapshot_interval": 0, "sample_interval": 0.001},
 "neighbor": {"skin_ratio": 0.15}, "fill": {"settle_energy_ratio": 1e-4}})";

const std::string kCampaign = R"({"name": "fuzz",
 "base": {"particles": {"count": 60}, "silo": {"diameter": 0.04}, "time": {"dt": 1e-5, "max_time": 0.5}},
 "fill_runs": {"time": {"max_time": 1.0}}, "discharge_runs": {"discharge": {"clog_time": 1}},
 "shapes": [{"label": "sphere", "particles": {"shape": "sphere", "diameter": 0.0099}},
            {"label": "rods", "particles": {"shape": "spherocylinder", "aspect_ratio": 2, "length": 0.012},
             "matrix": {"seeds": [3]}}],
 "matrix": {"orifice_mm": [30, 25], "rotation_hz": [0, 0.5], "seeds": [1, 2]},
 "analysis": {"flow_rate": {"min_exits": 5, "blocks": 4}, "fields": {"frames": 2}}})";

// Tokens that hostile or careless files hold.
const std::vector<std::string> kTokens = {
    "1e400", "-1e400", "1e-400", "0", "-0", "-1", "4294967396", "2147483648", "18446744073709551615",
    "18446744073709551616", "9223372036854775808", "1e300", "nan", "NaN", "Infinity", "null", "true",
    "\"\"", "\"../victim\"", "\"/abs\"", "\"a\\nb\"", "\"\\u001b[31m\"", "\"$(touch x)\"", "[]", "{}",
    "[[[[[[[[", "]]]]", "{\"a\":", "\"seed\": 1, \"seed\": 2", ",", ":", "\"", "\\", "\xff", "\x00",
    std::string(300, '9'), "1." + std::string(400, '0') + "1", "0.0000000000000000000000000000001"};

std::string mutate(std::string text, std::mt19937_64& rng) {
    auto pick = [&](std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng() % n); };
    const int count = 1 + static_cast<int>(pick(3));
    for (int m = 0; m < count; ++m) {
        const std::size_t at = pick(text.size() + 1);
        switch (pick(8)) {
        case 6:
        case 7: {  // another plausible number: the file stays JSON and reaches the range checks
            static const char* const kPlausible[] = {"0.5", "2", "1e-3", "100", "3", "0.02", "1e-6", "7", "0.9"};
            const std::size_t digit = text.find_first_of("0123456789", at);
            if (digit == std::string::npos) break;
            const std::size_t end = text.find_first_not_of("0123456789.eE+-", digit);
            text.replace(digit, (end == std::string::npos ? text.size() : end) - digit, kPlausible[pick(9)]);
            break;
        }
        case 0:  // delete a stretch
            text.erase(at, std::min<std::size_t>(pick(12) + 1, text.size() - std::min(at, text.size())));
            break;
        case 1:  // insert a token
            text.insert(at, kTokens[pick(kTokens.size())]);
            break;
        case 2: {  // replace a number by a token
            const std::size_t digit = text.find_first_of("0123456789", at);
            if (digit == std::string::npos) break;
            const std::size_t end = text.find_first_not_of("0123456789.eE+-", digit);
            text.replace(digit, (end == std::string::npos ? text.size() : end) - digit, kTokens[pick(kTokens.size())]);
            break;
        }
        case 3:  // a random byte
            text.insert(at, 1, static_cast<char>(pick(256)));
            break;
        case 4: {  // duplicate a stretch (duplicate keys, deeper nesting)
            const std::size_t length = std::min<std::size_t>(pick(40) + 1, text.size() - std::min(at, text.size()));
            text.insert(at, text.substr(at, length));
            break;
        }
        default:  // flip a byte
            if (!text.empty()) text[pick(text.size())] ^= static_cast<char>(1 << pick(8));
        }
    }
    return text;
}

void write(const fs::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

constexpr int kInProcess = 3000;
constexpr auto kTimeBudget = std::chrono::seconds(40);

TEST(FuzzInputs, RunConfigsAreAcceptedOrRefusedAsBadInput) {
    TempDir dir("silo_fuzz");
    std::mt19937_64 rng(24);
    const auto start = std::chrono::steady_clock::now();
    int accepted = 0, refused = 0, built = 0;
    for (int k = 0; k < kInProcess && std::chrono::steady_clock::now() - start < kTimeBudget; ++k) {
        const std::string text = mutate(kConfig, rng);
        const fs::path path = dir / "c.json";
        write(path, text);
        try {
            const silo::RunConfig c = silo::load_run_config(path.string());
            ++accepted;
            (void)silo::to_json(c).dump();
            (void)silo::estimate_run_bytes({c});
            // The fill's gas is where a config turns into memory: build the small ones.
            const double width = c.silo.diameter / silo::particle_length(c.particles);
            if (c.protocol == silo::Protocol::kFill && c.particles.count <= 2000 && width <= 50) {
                (void)silo::make_fill_gas(c);
                ++built;
            }
        } catch (const silo::ConfigError&) {
            ++refused;
        } catch (const std::exception& e) {
            ADD_FAILURE() << "mutation " << k << " threw " << typeid(e).name() << ": " << e.what() << "\ninput: " << text;
        }
    }
    std::printf("run configs: %d accepted (%d gases built), %d refused\n", accepted, built, refused);
    EXPECT_GT(refused, 0);
    EXPECT_GT(accepted, 0);  // the mutations are not all fatal: the accepting paths run too
}

TEST(FuzzInputs, CampaignFilesAreAcceptedOrRefusedAsBadInput) {
    TempDir dir("silo_fuzz");
    std::mt19937_64 rng(2024);
    const auto start = std::chrono::steady_clock::now();
    int accepted = 0, refused = 0;
    for (int k = 0; k < kInProcess && std::chrono::steady_clock::now() - start < kTimeBudget; ++k) {
        const std::string text = mutate(kCampaign, rng);
        const fs::path path = dir / "campaign.json";
        write(path, text);
        try {
            const silo::campaign::CampaignPlan plan = silo::campaign::load_campaign_file(path);
            ++accepted;
            for (const auto& spec : plan.tasks) {
                silo::db::Task task;
                static_cast<silo::db::TaskSpec&>(task) = spec;
                (void)silo::campaign::simulate_config_of(task).dump();
            }
        } catch (const silo::campaign::CampaignError&) {
            ++refused;
        } catch (const std::exception& e) {
            ADD_FAILURE() << "mutation " << k << " threw " << typeid(e).name() << ": " << e.what() << "\ninput: " << text;
        }
    }
    std::printf("campaign files: %d accepted, %d refused\n", accepted, refused);
    EXPECT_GT(refused, 0);
    EXPECT_GT(accepted, 0);
}

// The binary: exit code 0 or 2, never a signal. Valid configs run one step (a tiny budget).
int run_silo(std::vector<std::string> args) {
    args.insert(args.begin(), SILO_BINARY);
    return silo::test::run_to_end(args).code;
}

TEST(FuzzInputs, TheBinaryExitsWithZeroOrTwo) {
    TempDir dir("silo_fuzz");
    std::mt19937_64 rng(7);
    const auto start = std::chrono::steady_clock::now();
    int zero = 0, two = 0;
    for (int k = 0; k < 150 && std::chrono::steady_clock::now() - start < kTimeBudget; ++k) {
        const bool config = k % 2 == 0;
        const fs::path in = dir / (config ? "c.json" : "campaign.json");
        const fs::path out = dir / ("out" + std::to_string(k));
        const std::string text = mutate(config ? kConfig : kCampaign, rng);
        write(in, text);
        const int rc = config ? run_silo({"simulate", in.string(), "--out", out.string(), "--quiet", "--threads", "1",
                                          "--memory-limit", "200", "--halt-after-steps", "1"})
                              : run_silo({"campaign", "init", in.string(), "--dir", out.string()});
        if (rc == 0) ++zero;
        else if (rc == 2) ++two;
        else ADD_FAILURE() << "exit code " << rc << " for input: " << text;
    }
    std::printf("binary: %d exit 0, %d exit 2\n", zero, two);
    EXPECT_GT(two, 0);
}

}  // namespace
