// run_parallel: the items [0, count) of a job, taken one at a time from a shared counter by
// the calling thread and by workers of a small persistent pool. A worker that is slow to
// start (its core busy with another process, or with numpy's BLAS threads spinning after a
// matmul) only leaves more items to the caller: a call never waits for a worker that has not
// begun, so two threads are never much slower than one. Each item is processed by exactly one
// call, so results never depend on the number of threads or on who ran what.
#pragma once
#include <cstddef>

namespace pyskin {

// threads <= 0 means one per hardware thread.
int resolve_threads(int threads);

// A borrowed callable void(std::size_t item, int slot): a pointer to it and a trampoline, so
// handing a lambda to the pool never allocates (std::function would, for a lambda that
// captures a few references). slot is 0 on the calling thread and 1..threads-1 on workers:
// at most one item runs in a slot at a time, so per-slot scratch needs no locking.
class TaskRef {
public:
    template <class F>
    TaskRef(const F& f)
        : object_(&f), call_([](const void* o, std::size_t i, int s) { (*static_cast<const F*>(o))(i, s); }) {}
    void operator()(std::size_t item, int slot) const { call_(object_, item, slot); }

private:
    const void* object_;
    void (*call_)(const void*, std::size_t, int);
};

// Cores other than the caller's that nothing is running on right now (Linux: from
// /proc/loadavg's count of runnable threads, less the caller and this pool's spinning
// workers; elsewhere every other core). A helper that has to share a core with another
// process, or with numpy's BLAS threads (which spin for a while after each call), is
// preempted in the middle of its items and the caller then waits for them far longer than
// doing them itself would take: callers size their jobs with this.
int idle_cores();

// Runs task(item, slot) for every item in [0, count): the calling thread and up to
// threads - 1 pool workers take items in turn. With threads <= 1 or count <= 1, or while the
// pool runs another thread's job, every item runs here, in order. Returns when every item is
// done; rethrows the first exception (a slot that throws takes no further items; the others
// finish the job). Allocates nothing once the pool has its threads (up to 16 slots).
void run_parallel(std::size_t count, int threads, TaskRef task);

}  // namespace pyskin
