// A small fork-join thread pool of our own (no OpenMP runtime, so static links stay simple).
//
// parallel_for(n, fn) runs fn(task, worker) for task in [0, n) on the calling thread plus
// the pool's workers; tasks are handed out through one atomic counter. Workers spin for a
// short while after each job before sleeping, because the graph launches hundreds of small
// jobs per frame and a futex wake-up per node would cost more than many of the nodes.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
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
    // per-thread scratch. Returns when every task has finished. Not reentrant.
    void parallel_for(int64_t n, const std::function<void(int64_t, int)>& fn);

private:
    void worker_loop(int index);
    void run_tasks(int worker);

    std::vector<std::thread> workers_;
    std::mutex mu_;
    std::condition_variable cv_;
    const std::function<void(int64_t, int)>* job_ = nullptr;
    int64_t job_n_ = 0;
    std::atomic<int64_t> next_{0};
    std::atomic<int> busy_{0};
    std::atomic<uint64_t> generation_{0};
    bool stop_ = false;
};

// The process-wide pool the kernels use; resized by set_num_threads (default: 1 thread
// until the program chooses, so library users opt in to threading).
ThreadPool& global_pool();
void set_num_threads(int threads);
int num_threads();
int hardware_threads();

// Splits [0, n) into about `parts` contiguous chunks and runs fn(begin, end) on the pool.
void parallel_range(int64_t n, int64_t min_chunk, const std::function<void(int64_t, int64_t)>& fn);

}  // namespace exot
