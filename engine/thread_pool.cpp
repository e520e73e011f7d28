#include "engine/thread_pool.h"

#include <immintrin.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <memory>

namespace exot {

ThreadPool::ThreadPool(int threads) {
    const int extra = std::max(1, threads) - 1;
    for (int i = 0; i < extra; ++i) workers_.emplace_back([this, i] { worker_loop(i + 1); });
}

ThreadPool::~ThreadPool() {
    {
        std::lock_guard<std::mutex> lk(mu_);
        stop_ = true;
        generation_.fetch_add(1);
    }
    cv_.notify_all();
    for (auto& t : workers_) t.join();
}

namespace {
constexpr uint64_t pack_range(uint64_t lo, uint64_t hi) { return hi << 32 | lo; }

// Spin budgets, in time rather than pause counts (a pause takes 10 to 150 cycles depending on
// the core). A worker spins this long after a job for the next one, then sleeps: the graph's
// nodes follow each other within microseconds, so on a quiet machine a futex wake-up per node
// would cost more than many of the nodes.
constexpr auto kWorkerSpin = std::chrono::microseconds(100);
// The caller, out of tasks, spins this long for the workers still finishing theirs, then
// yields between checks: a worker that shares the caller's core can only finish if the caller
// lets it run.
constexpr auto kCallerSpin = std::chrono::microseconds(20);

// Whether another process is competing for the pool's cores: the OS took a core away from one
// of the pool's threads (an involuntary context switch) within the last kContendedFor. A thread
// that spins on a shared core burns the share the scheduler would otherwise give it when its
// tasks need it, and a spinning thread counts as a CPU hog the scheduler then preempts
// mid-task, holding up every thread that waits for that task. So under contention no thread of
// the pool spins: idle workers sleep at once and the waiting caller yields at once. Measured
// with one core kept busy (exot bench --contend, fp32, avx512): 1.83x the quiet frame
// spinning, 1.46x not; on a quiet machine spinning saves about 5% of an int8 frame (the futex
// wake-ups), so it stays there. Each thread checks its own count; the verdict is the pool's.
constexpr auto kContendedFor = std::chrono::milliseconds(200);

int64_t steady_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

bool note_contention(std::atomic<int64_t>& contended_until_ns) {
    const int64_t now = steady_ns();
#ifdef RUSAGE_THREAD
    thread_local long switches = -1;  // this thread's involuntary switches when last checked
    rusage u{};
    if (getrusage(RUSAGE_THREAD, &u) == 0 && u.ru_nivcsw != switches) {
        if (switches >= 0)
            contended_until_ns.store(now + std::chrono::nanoseconds(kContendedFor).count(), std::memory_order_relaxed);
        switches = u.ru_nivcsw;
    }
#endif
    return now < contended_until_ns.load(std::memory_order_relaxed);
}

// Spins with pauses until done() or the budget has passed; returns done().
template <class Done>
bool spin_until(Done done, std::chrono::microseconds budget) {
    const auto end = std::chrono::steady_clock::now() + budget;
    for (;;) {
        for (int i = 0; i < 64; ++i) {
            if (done()) return true;
            _mm_pause();
        }
        if (std::chrono::steady_clock::now() >= end) return done();
    }
}
}  // namespace

// The caller takes tasks from the front of the range, the workers from the back. Nodes split
// their output the same way every time (tasks in row order), so each thread keeps working on
// the same part of consecutive feature maps, which is still in its own L2 from the node before,
// while the shared range still balances the load when one thread starts late.
bool ThreadPool::take_task(int worker, int64_t& task) {
    uint64_t r = range_.load(std::memory_order_relaxed);
    for (;;) {
        const uint64_t lo = r & 0xFFFFFFFFu, hi = r >> 32;
        if (lo >= hi) return false;
        const uint64_t next = worker == 0 ? pack_range(lo + 1, hi) : pack_range(lo, hi - 1);
        if (range_.compare_exchange_weak(r, next, std::memory_order_relaxed)) {
            task = static_cast<int64_t>(worker == 0 ? lo : hi - 1);
            return true;
        }
    }
}

void ThreadPool::run_tasks(int worker) {
    int64_t i = 0;
    while (take_task(worker, i)) {
        try {
            (*job_)(i, worker);
        } catch (...) {
            std::lock_guard<std::mutex> lk(error_mu_);
            if (!error_) error_ = std::current_exception();
            range_.store(0, std::memory_order_relaxed);  // hand out no further tasks
        }
    }
}

void ThreadPool::worker_loop(int index) {
    const PoolScope own(*this);  // kernels inside this pool's tasks run on this pool
    uint64_t seen = 0;
    for (;;) {
        // Spin a little, unless the core is shared: the next node's job usually follows within
        // microseconds.
        uint64_t g = seen;
        if (!note_contention(contended_until_ns_))
            spin_until([&] { return (g = generation_.load(std::memory_order_acquire)) != seen; }, kWorkerSpin);
        if (g == seen) {
            std::unique_lock<std::mutex> lk(mu_);
            cv_.wait(lk, [&] { return generation_.load() != seen; });
            g = generation_.load();
        }
        seen = g;
        {
            std::lock_guard<std::mutex> lk(mu_);
            if (stop_) return;
        }
        // Join the open job, if any (it may already be closed, or be a newer one: the
        // acquiring exchange makes that job's fields visible either way).
        int j = joined_.load(std::memory_order_acquire);
        while ((j & kClosed) == 0) {
            if (joined_.compare_exchange_weak(j, j + 1, std::memory_order_acq_rel, std::memory_order_acquire)) {
                run_tasks(index);
                finished_.fetch_add(1, std::memory_order_release);
                break;
            }
        }
    }
}

void ThreadPool::parallel_for(int64_t n, const std::function<void(int64_t, int)>& fn) {
    if (n <= 0) return;
    // One job owns the workers at a time; a concurrent or nested call runs serially instead
    // of waiting, so two callers can never deadlock or share the job slot.
    bool idle = false;
    // (Also serially past 2^32 tasks, which the packed range cannot hold; no caller has that many.)
    if (workers_.empty() || n == 1 || n > int64_t{0xFFFFFFFF} ||
        !active_.compare_exchange_strong(idle, true, std::memory_order_acquire)) {
        for (int64_t i = 0; i < n; ++i) fn(i, 0);
        return;
    }
    job_ = &fn;
    range_.store(pack_range(0, static_cast<uint64_t>(n)), std::memory_order_relaxed);
    finished_.store(0, std::memory_order_relaxed);
    joined_.store(0, std::memory_order_release);   // open: publishes the job
    {
        std::lock_guard<std::mutex> lk(mu_);
        generation_.fetch_add(1, std::memory_order_release);
    }
    cv_.notify_all();
    run_tasks(0);
    // No tasks left: close the job and wait for the workers that joined it.
    const int joined = joined_.fetch_or(kClosed, std::memory_order_acq_rel) & ~kClosed;
    auto all_done = [&] { return finished_.load(std::memory_order_acquire) == joined; };
    if (!all_done() && (note_contention(contended_until_ns_) || !spin_until(all_done, kCallerSpin)))
        while (!all_done()) std::this_thread::yield();
    job_ = nullptr;
    std::exception_ptr error;
    {
        std::lock_guard<std::mutex> lk(error_mu_);
        error.swap(error_);
    }
    active_.store(false, std::memory_order_release);
    if (error) std::rethrow_exception(error);
}

namespace {
thread_local ThreadPool* t_current = nullptr;  // installed by PoolScope

// The process pool: owned under the mutex, published through the atomic for the lock-free
// lookup in current_pool().
std::mutex g_pool_mu;
std::shared_ptr<ThreadPool> g_pool;
std::atomic<ThreadPool*> g_pool_ptr{nullptr};
int g_threads = 1;

std::shared_ptr<ThreadPool> process_pool_locked() {
    if (!g_pool) {
        g_pool = std::make_shared<ThreadPool>(g_threads);
        g_pool_ptr.store(g_pool.get(), std::memory_order_release);
    }
    return g_pool;
}
}  // namespace

PoolScope::PoolScope(ThreadPool& pool) : previous_(t_current) { t_current = &pool; }
PoolScope::~PoolScope() { t_current = previous_; }

ThreadPool& current_pool() {
    if (ThreadPool* p = t_current) return *p;
    if (ThreadPool* p = g_pool_ptr.load(std::memory_order_acquire)) return *p;
    return *process_pool();  // first use: create it (the process keeps it alive)
}

std::shared_ptr<ThreadPool> process_pool() {
    std::lock_guard<std::mutex> lk(g_pool_mu);
    return process_pool_locked();
}

void set_num_threads(int threads) {
    std::lock_guard<std::mutex> lk(g_pool_mu);
    threads = std::max(1, threads);
    if (g_pool && g_threads == threads) return;
    g_threads = threads;
    g_pool = std::make_shared<ThreadPool>(threads);
    g_pool_ptr.store(g_pool.get(), std::memory_order_release);
}

int num_threads() {
    std::lock_guard<std::mutex> lk(g_pool_mu);
    return g_threads;
}

int hardware_threads() {
    const unsigned n = std::thread::hardware_concurrency();
    return n == 0 ? 1 : static_cast<int>(n);
}

void parallel_range(int64_t n, int64_t min_chunk, const std::function<void(int64_t, int64_t)>& fn) {
    if (n <= 0) return;
    ThreadPool& pool = current_pool();
    const int64_t parts = std::min<int64_t>(pool.size(), std::max<int64_t>(1, n / std::max<int64_t>(1, min_chunk)));
    if (parts <= 1) {
        fn(0, n);
        return;
    }
    pool.parallel_for(parts, [&](int64_t p, int) {
        const int64_t b = n * p / parts, e = n * (p + 1) / parts;
        if (b < e) fn(b, e);
    });
}

}  // namespace exot
