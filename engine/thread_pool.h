// A small fork-join thread pool of our own (no OpenMP runtime, so static links stay simple), and
// which pool a computation runs on (current_pool, PoolScope, the process pool).
//
// parallel_for(n, fn) runs fn(task, worker) for task in [0, n) on the calling thread plus
// the pool's workers; tasks are handed out one at a time from one atomic range as threads free
// up, the caller taking them from the front and the workers from the back (see take_task), so
// a thread slowed down by another process on its core simply takes fewer of them (callers cut
// their work into several tasks per thread for that: gemm_driver.h's make_grid). Workers spin
// for about 100 us after each job before sleeping, because the graph launches hundreds of small
// jobs per frame and a futex wake-up per node would cost more than many of the nodes; the
// caller, once out of tasks, spins briefly for the joined workers and then yields to them.
// Neither spins while its core is shared with another process (the OS preempted it in the last
// 200 ms): there spinning only spends the share its tasks need (see note_contention).
// A worker joins a job only while it is open: the caller closes it once it has run out of
// tasks and then waits only for the workers that joined, so a worker that the OS has not
// scheduled in time (another process on the core) never holds the caller up.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace exot {

class ThreadPool {
public:
    // threads = total number of threads including the caller (>= 1).
    explicit ThreadPool(int threads);
    ~ThreadPool();
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;

    int size() const { return static_cast<int>(workers_.size()) + 1; }

    // fn(task_index, worker_index): worker_index in [0, size()) so callers can keep
    // per-thread scratch. Returns when every task has finished. Safe to call from several
    // threads at once and from inside a task: while one call owns the workers, any other
    // call runs all of its tasks on its own thread (worker index 0), so results do not depend
    // on who got the workers. The first exception thrown by a task stops the handing out of
    // further tasks and is rethrown here once the running ones have finished.
    void parallel_for(int64_t n, const std::function<void(int64_t, int)>& fn);
    // True while a parallel_for owns the workers (for tests).
    bool busy() const { return active_.load(std::memory_order_acquire); }

private:
    void worker_loop(int index);
    void run_tasks(int worker);
    bool take_task(int worker, int64_t& task);

    std::vector<std::thread> workers_;
    std::mutex mu_;
    std::condition_variable cv_;
    const std::function<void(int64_t, int)>* job_ = nullptr;
    // Tasks not yet handed out, [lo, hi) packed as hi << 32 | lo.
    std::atomic<uint64_t> range_{0};
    // Workers that joined the current job, with kClosed set while no job takes joiners; and how
    // many of the joined ones have finished.
    static constexpr int kClosed = 1 << 30;
    std::atomic<int> joined_{kClosed};
    std::atomic<int> finished_{0};
    std::atomic<uint64_t> generation_{0};
    std::atomic<bool> active_{false};  // a parallel_for owns the workers
    std::atomic<int64_t> contended_until_ns_{0};  // no thread spins before then (steady clock)
    std::mutex error_mu_;
    std::exception_ptr error_;         // first exception of the current job
    bool stop_ = false;
};

// Which pool a computation runs on. Kernels ask current_pool(): the pool a PoolScope installed
// on the calling thread (a Tracker's own pool for the duration of its frame), else the process
// pool. A pool's workers see their own pool as current while they run its tasks, so a nested
// parallel_for from a task runs serially on that worker, as it does on any busy pool. The
// lookup is a thread_local read plus, without a scope, one atomic load: no lock per kernel.
ThreadPool& current_pool();

// Makes `pool` the current pool of this thread until destroyed (restoring the previous one).
// Scopes nest; the pool must outlive the scope.
class PoolScope {
public:
    explicit PoolScope(ThreadPool& pool);
    ~PoolScope();
    PoolScope(const PoolScope&) = delete;
    PoolScope& operator=(const PoolScope&) = delete;

private:
    ThreadPool* previous_;
};

// The process pool: what current_pool() gives outside any PoolScope; sized by set_num_threads
// (default: 1 thread until the program chooses, so library users opt in to threading).
// set_num_threads replaces it: a computation outside any scope must not be running then. Holders
// of process_pool()'s handle keep the pool they got alive across a replacement, so a caller that
// runs under PoolScope(*process_pool()) is safe from it.
std::shared_ptr<ThreadPool> process_pool();
void set_num_threads(int threads);
int num_threads();
int hardware_threads();

// Splits [0, n) into at most current_pool().size() contiguous chunks of at least min_chunk
// (or one chunk) and runs fn(begin, end) on the current pool.
void parallel_range(int64_t n, int64_t min_chunk, const std::function<void(int64_t, int64_t)>& fn);

}  // namespace exot
