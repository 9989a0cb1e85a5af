// A test-only Google Benchmark binary for tests/bench_track/bench_track_test.py: two tiny CPU-bound
// benchmarks, one of which does three times the work when DUET_BENCH_PROBE_SLOW=1 (a deliberate regression
// the tracking script must name, while it leaves the steady one alone).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>

namespace {

/// A fixed amount of integer work the compiler cannot fold away.
std::uint64_t work(int rounds) {
  std::uint64_t x = 0x9E3779B97F4A7C15ull;
  for (int i = 0; i < rounds; ++i) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    benchmark::DoNotOptimize(x);
  }
  return x;
}

bool slowed() {
  const char* v = std::getenv("DUET_BENCH_PROBE_SLOW");
  return v != nullptr && std::strcmp(v, "1") == 0;
}

void BM_ProbeSteady(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(work(2000));
}

void BM_ProbeSlowed(benchmark::State& state) {
  const int rounds = slowed() ? 6000 : 2000;
  for (auto _ : state) benchmark::DoNotOptimize(work(rounds));
}

}  // namespace

BENCHMARK(BM_ProbeSteady);
BENCHMARK(BM_ProbeSlowed);
BENCHMARK_MAIN();
