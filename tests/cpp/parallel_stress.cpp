// Stress test of run_parallel (cpp/parallel.h), built with ThreadSanitizer by
// tests/test_parallel.py: every item runs exactly once, its writes are visible to the caller
// when run_parallel returns, no slot runs two items at once, exceptions reach the caller, and
// concurrent callers (the second one runs inline) are correct. Exits non-zero on a failure;
// TSan reports data races itself (halt_on_error).
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include "parallel.h"

using pyskin::run_parallel;

namespace {

int failures = 0;

void check(bool ok, const char* what, std::size_t a, std::size_t b) {
    if (!ok && failures++ < 20) std::fprintf(stderr, "FAIL: %s (%zu, %zu)\n", what, a, b);
}

void round(std::mt19937& rng, int caller) {
    const std::size_t count = rng() % 200;
    const int threads = 1 + static_cast<int>(rng() % 5);
    const std::size_t spin = rng() % 3;  // items of different lengths
    std::vector<int> hits(count, 0);     // plain ints: a second writer would be a race TSan sees
    std::vector<std::atomic<int>> busy(static_cast<std::size_t>(threads));
    for (auto& b : busy) b.store(0);
    run_parallel(count, threads, [&](std::size_t i, int slot) {
        check(slot >= 0 && slot < threads, "slot in range", static_cast<std::size_t>(slot), threads);
        check(busy[static_cast<std::size_t>(slot)].fetch_add(1) == 0, "one item per slot at a time", i, slot);
        volatile double x = 0;
        for (std::size_t k = 0; k < spin * 200; ++k) x = x + 1.0;
        hits[i] += 1;
        busy[static_cast<std::size_t>(slot)].fetch_sub(1);
    });
    for (std::size_t i = 0; i < count; ++i) check(hits[i] == 1, "every item exactly once", i, caller);
}

void exceptions(std::mt19937& rng) {
    const std::size_t count = 2 + rng() % 50;
    const std::size_t bad = rng() % count;
    bool caught = false;
    try {
        run_parallel(count, 3, [&](std::size_t i, int) {
            if (i == bad) throw std::runtime_error("item failed");
        });
    } catch (const std::runtime_error&) {
        caught = true;
    }
    check(caught, "an item's exception reaches the caller", bad, count);
}

}  // namespace

int main(int argc, char** argv) {
    const int rounds = argc > 1 ? std::atoi(argv[1]) : 2000;
    std::thread other([&] {  // a second caller, racing for the pool
        std::mt19937 rng(2);
        for (int r = 0; r < rounds / 2; ++r) round(rng, 1);
    });
    std::mt19937 rng(1);
    for (int r = 0; r < rounds; ++r) {
        round(rng, 0);
        if (r % 10 == 0) exceptions(rng);
    }
    other.join();
    if (failures) {
        std::fprintf(stderr, "%d failures\n", failures);
        return 1;
    }
    std::printf("ok: %d rounds\n", rounds);
    return 0;
}
