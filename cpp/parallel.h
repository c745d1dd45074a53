// parallel_for: splits [0, n) into contiguous chunks, one per thread, on a small persistent
// pool of worker threads (so a 0.1 ms job can still use every core). Each index is processed
// by exactly one call, so results never depend on the number of threads.
#pragma once
#include <algorithm>
#include <cstddef>
#include <exception>
#include <vector>

namespace pyskin {

// threads <= 0 means one per hardware thread.
int resolve_threads(int threads);

// A borrowed callable void(int): a pointer to it and a trampoline, so handing a lambda to the
// pool never allocates (std::function would, for a lambda that captures a few references).
class TaskRef {
public:
    template <class F>
    TaskRef(const F& f) : object_(&f), call_([](const void* o, int w) { (*static_cast<const F*>(o))(w); }) {}
    void operator()(int w) const { call_(object_, w); }

private:
    const void* object_;
    void (*call_)(const void*, int);
};

// Runs task(w) for w in [0, count) at once: w = 0 on the calling thread, the others on pool
// workers. When the pool is already busy (another thread's job), every task runs here, in
// order, so concurrent callers are always correct. Rethrows the first exception. Allocates
// nothing once the pool has its threads (up to 16 tasks).
void run_parallel(int count, TaskRef task);

// fn(begin, end, worker) for chunks of [0, n). Runs inline when one thread suffices.
template <class Fn>
void parallel_for(std::size_t n, int threads, Fn&& fn) {
    const std::size_t t = std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), std::max<std::size_t>(n, 1));
    if (t <= 1) {
        fn(std::size_t{0}, n, 0);
        return;
    }
    run_parallel(static_cast<int>(t), [&](int w) {
        const std::size_t k = static_cast<std::size_t>(w);
        fn(n * k / t, n * (k + 1) / t, w);
    });
}

}  // namespace pyskin
