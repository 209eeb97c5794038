// The whole-run checks of `silo selftest` on its short rotating discharge (validation/
// discharge_checks.hpp, sizes from validation/selftest.hpp): one and two CPU threads, the CPU and
// the GPU give the same bits, a halted and resumed run those of an uninterrupted one; each
// comparison fails when one particle of one side is nudged by 1e-9 m/s; and the turntable check
// (the bottom rotating under a sphere) passes on every backend.
#include <cmath>
#include <memory>

#include "tests/common/expect_rows.hpp"
#include "tests/common/temp_dir.hpp"
#include "tests/engine/backend_param.hpp"
#include "validation/discharge_checks.hpp"
#include "validation/selftest.hpp"
#include "validation/turntable.hpp"

using namespace silo;
using namespace silo::test;
using namespace silo::validation;

namespace {

// The pile is dropped once for all tests of this file (a second of CPU).
class ShortDischargeChecks : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new TempDir("silo_selftest_pile");
        const DischargePlan plan;
        discharge_ = new ShortDischarge(make_short_discharge(dir_->path().string(), plan.count,
                                                             plan.settle_seconds, plan.seconds));
    }
    static void TearDownTestSuite() {
        delete discharge_;
        delete dir_;
    }
    static TempDir* dir_;
    static ShortDischarge* discharge_;
};
TempDir* ShortDischargeChecks::dir_ = nullptr;
ShortDischarge* ShortDischargeChecks::discharge_ = nullptr;

// A particle 1e-9 m/s faster: far below anything physical, far above rounding (one bit of a
// velocity at rest could be lost in the next force).
void nudge(SimState& s) { s.v[0].z += 1e-9; }

}  // namespace

TEST_F(ShortDischargeChecks, OneAndTwoThreadsGiveTheSameBits) {
    const DischargePlan plan;
    auto one = make_cpu_backend(1), two = make_cpu_backend(2);
    expect_all_pass(backends_agree("CPU 1 vs 2 threads", *one, *two, discharge_->start, plan.thread_chunks,
                                   plan.chunk_steps, true));
}

TEST_F(ShortDischargeChecks, BackendComparisonFailsOnANudgedParticle) {
    const DischargePlan plan;
    auto one = make_cpu_backend(1), two = make_cpu_backend(1);
    expect_fail(backends_agree("nudged", *one, *two, discharge_->start, 1, 10, true, nudge), "values differing");
}

TEST_F(ShortDischargeChecks, CpuAndGpuGiveTheSameBits) {
    SILO_BACKEND_OR_SKIP(gpu, "cuda");
    const DischargePlan plan;
    auto cpu = make_cpu_backend(1);
    expect_all_pass(backends_agree("CPU vs GPU", *cpu, *gpu, discharge_->start, plan.chunks, plan.chunk_steps, false));
}

TEST_F(ShortDischargeChecks, ResumedEqualsUninterruptedOnTheCpu) {
    const DischargePlan plan;
    TempDir runs("silo_selftest_resume");
    expect_all_pass(resume_equals_uninterrupted([] { return make_cpu_backend(1); }, discharge_->config,
                                                runs.path().string(), plan.halt, plan.every));
}

TEST_F(ShortDischargeChecks, ResumedEqualsUninterruptedOnTheGpu) {
    SILO_BACKEND_OR_SKIP(probe, "cuda");
    const DischargePlan plan;
    TempDir runs("silo_selftest_resume");
    const BackendFactory gpu = [] {
        std::string why;
        return make_cuda_backend(0, why);
    };
    expect_all_pass(resume_equals_uninterrupted(gpu, discharge_->config, runs.path().string(), plan.halt, plan.every));
}

TEST_F(ShortDischargeChecks, ResumeComparisonFailsWhenTheCheckpointIsNudged) {
    const DischargePlan plan;
    TempDir runs("silo_selftest_resume");
    const Rows rows = resume_equals_uninterrupted([] { return make_cpu_backend(1); }, discharge_->config,
                                                  runs.path().string(), plan.halt, plan.every, nudge);
    expect_fail(rows, "final state values differing");
    expect_fail(rows, "time-series values differing");
}

class Turntable : public ::testing::TestWithParam<std::string> {};

TEST_P(Turntable, SphereRollsAtTwoSeventhsOmega) {
    SILO_BACKEND_OR_SKIP(backend, GetParam());
    expect_all_pass(sphere_on_turntable(*backend));
}

INSTANTIATE_TEST_SUITE_P(Backends, Turntable, ::testing::ValuesIn(silo::test::all_backends()), silo::test::backend_name);
