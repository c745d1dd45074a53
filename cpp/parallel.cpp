#include "parallel.h"

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <pthread.h>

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

// Workers sleep on a condition variable until a job is posted; a job is one generation.
// The pool is created on first use and never destroyed (threads blocked at exit are simply
// ended with the process); after fork() the child gets a fresh pool.
constexpr int kSpinMicros = 200;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    __asm__ __volatile__("yield");
#endif
}

// Busy-waits while busy() holds, for at most kSpinMicros (the caller then sleeps on a
// condition variable): cheaper than a futex wake-up when the wait is short.
template <class Busy>
void spin_while(Busy&& busy) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(kSpinMicros);
    for (int i = 0; busy(); ++i) {
        cpu_relax();
        if ((i & 63) == 63 && std::chrono::steady_clock::now() >= until) return;
    }
}

class Pool {
public:
    void run(int count, TaskRef task) {
        std::unique_lock<std::mutex> busy(busy_, std::try_to_lock);
        if (!busy.owns_lock()) {  // someone else's job is running: do ours here, in order
            for (int w = 0; w < count; ++w) task(w);
            return;
        }
        grow(count - 1);
        std::array<std::exception_ptr, 16> small;
        std::vector<std::exception_ptr> large;
        if (count > static_cast<int>(small.size())) large.resize(static_cast<std::size_t>(count));
        std::exception_ptr* errors = large.empty() ? small.data() : large.data();
        {
            std::lock_guard<std::mutex> lock(m_);
            task_ = &task;
            errors_ = errors;
            wanted_ = count - 1;
            pending_.store(count - 1, std::memory_order_relaxed);
            ++generation_;
            posted_.store(generation_, std::memory_order_release);
        }
        wake_.notify_all();
        try {
            task(0);
        } catch (...) {
            errors[0] = std::current_exception();
        }
        // The workers usually finish within microseconds of this thread: spin briefly before
        // sleeping, since a futex wake-up costs more than a small job (tens of us in a VM).
        spin_while([&] { return pending_.load(std::memory_order_acquire) != 0; });
        {
            std::unique_lock<std::mutex> lock(m_);
            done_.wait(lock, [&] { return pending_.load(std::memory_order_acquire) == 0; });
            task_ = nullptr;
        }
        for (int w = 0; w < count; ++w)
            if (errors[w]) std::rethrow_exception(errors[w]);
    }

private:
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
            // Spin a little before sleeping: jobs come in bursts (a batch, a slider drag), and
            // waking a sleeping thread costs about as much as a small job.
            spin_while([&] { return posted_.load(std::memory_order_acquire) == seen; });
            {
                std::unique_lock<std::mutex> lock(m_);
                wake_.wait(lock, [&] { return generation_ != seen; });
                seen = generation_;
                if (id > wanted_) continue;  // this job needs fewer workers
                task = task_;
                errors = errors_;
            }
            try {
                (*task)(id);
            } catch (...) {
                errors[id] = std::current_exception();
            }
            if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
                std::lock_guard<std::mutex> lock(m_);  // the caller checks pending_ under m_ before it sleeps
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
    unsigned long generation_ = 0;
    std::atomic<unsigned long> posted_{0};  // generation_, readable without the lock
    int wanted_ = 0;
    std::atomic<int> pending_{0};  // workers still running the current job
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

void run_parallel(int count, TaskRef task) {
    if (count <= 1) {
        if (count == 1) task(0);
        return;
    }
    pool().run(count, task);
}

}  // namespace pyskin
