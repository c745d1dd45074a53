#include "parallel.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <pthread.h>
#include <unistd.h>

namespace pyskin {

int resolve_threads(int threads) {
    if (threads > 0) return threads;
    // hardware_concurrency() reads /sys on Linux (microseconds): ask once.
    static const int hw = [] {
        const unsigned n = std::thread::hardware_concurrency();
        return n ? static_cast<int>(n) : 1;
    }();
    return hw;
}

namespace {

// How long a thread busy-waits before it sleeps on a condition variable. A worker spins
// after a job because jobs come in bursts (a batch, a slider drag) and waking a sleeping
// thread costs about as much as a small job; but a spinning thread holds a core that another
// process, or numpy's BLAS, may need, so the spin is short. The caller spins while workers
// finish the items they began, which are short.
constexpr int kWorkerSpinMicros = 50;
constexpr int kCallerSpinMicros = 200;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    __asm__ __volatile__("yield");
#endif
}

// Busy-waits while busy() holds, for at most `micros`. Every 64 pauses (a few microseconds)
// it yields the core: the thread it waits for may be runnable on this very core (the
// scheduler often wakes a worker beside its caller, and another process may hold the other
// core), and pausing alone would keep it off until the time slice ends.
template <class Busy>
void spin_while(int micros, Busy&& busy) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(micros);
    for (int i = 0; busy(); ++i) {
        cpu_relax();
        if ((i & 63) == 63) {
            if (std::chrono::steady_clock::now() >= until) return;
            std::this_thread::yield();
        }
    }
}

// Threads that are runnable on the whole machine right now, the caller included, from
// /proc/loadavg's fourth field ("running/total"); -1 where it cannot be read (not Linux).
// A pread of the open file costs about half a microsecond.
int runnable_threads() {
#ifdef __linux__
    static const int fd = ::open("/proc/loadavg", O_RDONLY | O_CLOEXEC);
    if (fd < 0) return -1;
    char buf[128];
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    if (n <= 0) return -1;
    buf[n] = '\0';
    const char* p = buf;
    for (int field = 0; field < 3 && *p; ++p)
        if (*p == ' ') ++field;
    int running = 0;
    for (; *p >= '0' && *p <= '9'; ++p) running = 10 * running + (*p - '0');
    return *p == '/' ? running : -1;
#else
    return -1;
#endif
}

// Workers sleep on a condition variable until a job is posted; a job is one generation.
// Who is in a job is one atomic word, (generation, open, workers inside): a worker joins
// only the generation it was woken for and only while it is open; the caller closes it,
// without a lock, once no item is left to take, and waits for the workers inside to leave,
// so no worker touches a job after run() returns and the caller never waits on a mutex that
// a worker holds (a worker preempted while holding one would stall the caller for a whole
// time slice). The pool is created on first use and never destroyed (threads blocked at exit
// are simply ended with the process); after fork() the child gets a fresh pool.
class Pool {
public:
    void run(std::size_t count, int threads, TaskRef task) {
        std::unique_lock<std::mutex> busy(busy_, std::try_to_lock);
        if (!busy.owns_lock()) {  // someone else's job is running: do ours here, in order
            for (std::size_t i = 0; i < count; ++i) task(i, 0);
            return;
        }
        const int helpers = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads - 1), count - 1));
        grow(helpers);
        std::array<std::exception_ptr, 16> small;
        std::vector<std::exception_ptr> large;
        const std::size_t slots = static_cast<std::size_t>(helpers) + 1;
        if (slots > small.size()) large.resize(slots);
        std::exception_ptr* errors = large.empty() ? small.data() : large.data();
        {
            std::lock_guard<std::mutex> lock(m_);
            task_ = &task;
            errors_ = errors;
            count_ = count;
            wanted_ = helpers;
            next_.store(0, std::memory_order_relaxed);
            ++generation_;
            state_.store(word(generation_, true, 0), std::memory_order_release);  // nobody is inside
            posted_.store(generation_, std::memory_order_release);
        }
        wake_.notify_all();
        take_items(task, 0, errors);
        // Nothing left to take: close the job to late workers, then wait for the items that
        // the workers inside began (short: each is one small piece of the job).
        state_.fetch_and(~kOpen, std::memory_order_acq_rel);
        spin_while(kCallerSpinMicros, [&] { return inside(state_.load(std::memory_order_acquire)) != 0; });
        if (inside(state_.load(std::memory_order_acquire)) != 0) {
            std::unique_lock<std::mutex> lock(m_);
            done_.wait(lock, [&] { return inside(state_.load(std::memory_order_acquire)) == 0; });
        }
        for (std::size_t s = 0; s < slots; ++s)
            if (errors[s]) std::rethrow_exception(errors[s]);
    }

private:
    // state_: generation in the high 32 bits, then the open bit, then the workers inside.
    static constexpr std::uint64_t kOpen = std::uint64_t{1} << 31;
    static constexpr std::uint64_t word(unsigned long generation, bool open, std::uint64_t in) {
        return (static_cast<std::uint64_t>(generation & 0xffffffffu) << 32) | (open ? kOpen : 0) | in;
    }
    static constexpr std::uint64_t inside(std::uint64_t s) { return s & (kOpen - 1); }

    // Enters the job of `generation` if it is still open.
    bool join(unsigned long generation) {
        std::uint64_t s = state_.load(std::memory_order_acquire);
        for (;;) {
            if ((s >> 32) != (generation & 0xffffffffu) || !(s & kOpen)) return false;
            if (state_.compare_exchange_weak(s, s + 1, std::memory_order_acq_rel, std::memory_order_acquire))
                return true;
        }
    }

    // Takes runs of items until none is left: each run is a share of what remains (guided
    // self-scheduling), so threads that start together split the job into a few long
    // contiguous runs, and the last runs, which a late or preempted thread may hold up, are
    // single items.
    void take_items(const TaskRef& task, int slot, std::exception_ptr* errors) {
        const std::size_t share = 2 * static_cast<std::size_t>(wanted_ + 1);
        std::size_t first = next_.load(std::memory_order_relaxed);
        for (;;) {
            if (first >= count_) return;
            const std::size_t run = std::max<std::size_t>(1, (count_ - first) / share);
            if (!next_.compare_exchange_weak(first, first + run, std::memory_order_relaxed)) continue;
            try {
                for (std::size_t i = first; i < first + run; ++i) task(i, slot);
            } catch (...) {
                errors[slot] = std::current_exception();
                return;
            }
            first = next_.load(std::memory_order_relaxed);
        }
    }

    void grow(int workers) {
        while (static_cast<int>(threads_.size()) < workers) {
            const int id = static_cast<int>(threads_.size()) + 1;
            threads_.emplace_back([this, id] { loop(id); });
            threads_.back().detach();
        }
    }

    void loop(int id) {
        unsigned long seen = 0;
        for (;;) {
            const TaskRef* task;
            std::exception_ptr* errors;
            spinning.fetch_add(1, std::memory_order_relaxed);
            spin_while(kWorkerSpinMicros, [&] { return posted_.load(std::memory_order_acquire) == seen; });
            spinning.fetch_sub(1, std::memory_order_relaxed);
            {
                std::unique_lock<std::mutex> lock(m_);
                wake_.wait(lock, [&] { return generation_ != seen; });
                seen = generation_;
                if (id > wanted_) continue;  // this job needs fewer workers
                task = task_;
                errors = errors_;
            }
            if (!join(seen)) continue;  // too late: the caller took every item
            take_items(*task, id, errors);
            const std::uint64_t left = state_.fetch_sub(1, std::memory_order_acq_rel) - 1;
            if (inside(left) == 0 && !(left & kOpen)) {
                std::lock_guard<std::mutex> lock(m_);  // the caller checks state_ under m_ before it sleeps
                done_.notify_one();
            }
        }
    }

    std::mutex busy_;  // held by the thread whose job the pool is running
    std::mutex m_;
    std::condition_variable wake_, done_;
    std::vector<std::thread> threads_;
    const TaskRef* task_ = nullptr;
    std::exception_ptr* errors_ = nullptr;
    std::size_t count_ = 0;
    std::atomic<std::size_t> next_{0};  // the next item to take
    unsigned long generation_ = 0;
    std::atomic<unsigned long> posted_{0};  // generation_, readable without the lock
    std::atomic<std::uint64_t> state_{0};   // see word()
    int wanted_ = 0;

public:
    std::atomic<int> spinning{0};  // workers busy-waiting for a job (runnable, but ours)
};

std::atomic<Pool*> g_pool{nullptr};
std::mutex g_pool_create;

void forget_pool_in_child() { g_pool.store(nullptr); }  // the parent's workers do not exist here

Pool& pool() {
    Pool* p = g_pool.load(std::memory_order_acquire);
    if (p) return *p;
    std::lock_guard<std::mutex> lock(g_pool_create);
    p = g_pool.load();
    if (!p) {
        static bool registered = (pthread_atfork(nullptr, nullptr, forget_pool_in_child), true);
        (void)registered;
        p = new Pool();  // never deleted, see the class comment
        g_pool.store(p, std::memory_order_release);
    }
    return *p;
}

}  // namespace

int idle_cores() {
    const int cores = resolve_threads(0);
    const int running = runnable_threads();
    if (running <= 0) return cores - 1;
    const Pool* p = g_pool.load(std::memory_order_acquire);
    const int ours = 1 + (p ? p->spinning.load(std::memory_order_relaxed) : 0);  // the caller and spinning workers
    return std::max(0, std::min(cores - 1, cores - 1 - (running - ours)));
}

void run_parallel(std::size_t count, int threads, TaskRef task) {
    if (count <= 1 || threads <= 1) {
        for (std::size_t i = 0; i < count; ++i) task(i, 0);
        return;
    }
    pool().run(count, threads, task);
}

}  // namespace pyskin
