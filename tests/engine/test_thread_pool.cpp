// The thread pool under concurrent, nested and failing callers: every task runs exactly
// once, a call made while another owns the workers runs serially on its own thread, and a
// task's exception reaches the caller with the pool still usable; and which pool is current
// (a PoolScope's, a worker's own, else the process pool).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "engine/thread_pool.h"

using namespace exot;

namespace {

// n tasks each add their index + 1 to their own slot; returns false on any lost or repeated task.
bool run_and_check(ThreadPool& pool, int64_t n, std::vector<int64_t>& slots) {
    slots.assign(size_t(n), 0);
    pool.parallel_for(n, [&](int64_t t, int w) {
        if (w < 0 || w >= pool.size()) throw std::logic_error("worker index out of range");
        slots[size_t(t)] += t + 1;
    });
    for (int64_t t = 0; t < n; ++t)
        if (slots[size_t(t)] != t + 1) return false;
    return true;
}

}  // namespace

TEST_CASE("two threads calling parallel_for on one pool at once") {
    for (int threads : {2, 3}) {
        ThreadPool pool(threads);
        std::atomic<int> failures{0};
        auto caller = [&](int seed) {
            std::vector<int64_t> slots;
            for (int it = 0; it < 1000; ++it)
                if (!run_and_check(pool, 1 + (it * 7 + seed) % 37, slots)) ++failures;
        };
        std::thread a(caller, 1), b(caller, 2);
        caller(3);  // and the main thread too
        a.join();
        b.join();
        CHECK(failures == 0);
        CHECK_FALSE(pool.busy());
    }
}

TEST_CASE("a call from inside a task runs serially instead of deadlocking") {
    ThreadPool pool(2);
    std::atomic<int64_t> sum{0};
    pool.parallel_for(4, [&](int64_t outer, int) {
        pool.parallel_for(5, [&](int64_t inner, int w) {
            CHECK(w == 0);  // serial: the calling thread's own index
            sum += outer * 10 + inner;
        });
    });
    CHECK(sum == (0 + 10 + 20 + 30) * 5 + 4 * (0 + 1 + 2 + 3 + 4));
}

TEST_CASE("a task's exception reaches the caller and the pool keeps working") {
    ThreadPool pool(2);
    for (int64_t bad : {int64_t(0), int64_t(1), int64_t(63)}) {
        std::atomic<int> ran{0};
        CHECK_THROWS_WITH_AS(pool.parallel_for(64,
                                               [&](int64_t t, int) {
                                                   ++ran;
                                                   if (t == bad) throw std::runtime_error("task failed");
                                               }),
                             "task failed", std::runtime_error);
        CHECK(ran >= 1);
        CHECK_FALSE(pool.busy());
        std::vector<int64_t> slots;
        CHECK(run_and_check(pool, 100, slots));
    }
}

TEST_CASE("parallel_range on the process pool from two threads") {
    set_num_threads(2);
    std::atomic<int> failures{0};
    auto caller = [&] {
        for (int it = 0; it < 300; ++it) {
            const int64_t n = 1000 + it % 17;
            std::vector<int> hit(size_t(n), 0);
            parallel_range(n, 1, [&](int64_t b, int64_t e) {
                for (int64_t i = b; i < e; ++i) ++hit[size_t(i)];
            });
            for (int h : hit)
                if (h != 1) ++failures;
        }
    };
    std::thread a(caller), b(caller);
    a.join();
    b.join();
    CHECK(failures == 0);
    set_num_threads(1);
}

TEST_CASE("the caller takes tasks from the front and the workers from the back") {
    ThreadPool pool(2);
    for (int round = 0; round < 50; ++round) {
        const int64_t n = 64;
        std::vector<int> who(size_t(n), -1);
        pool.parallel_for(n, [&](int64_t t, int w) {
            // Enough work per task that the worker usually joins before the caller is done.
            volatile double x = 0;
            for (int k = 0; k < 2000; ++k) x = x + k;
            who[size_t(t)] = w;
        });
        // Every task ran once; the caller's tasks are a prefix, the worker's the rest.
        int64_t split = 0;
        while (split < n && who[size_t(split)] == 0) ++split;
        INFO("round " << round << ": caller ran tasks [0, " << split << ")");
        for (int64_t t = split; t < n; ++t) CHECK(who[size_t(t)] == 1);
    }
}

TEST_CASE("current_pool: the process pool outside any scope, a PoolScope's pool inside it") {
    set_num_threads(2);
    ThreadPool& process = current_pool();
    CHECK(&process == process_pool().get());
    CHECK(process.size() == 2);
    ThreadPool own(3), inner(1);
    {
        const PoolScope scope(own);
        CHECK(&current_pool() == &own);
        {
            const PoolScope nested(inner);
            CHECK(&current_pool() == &inner);
        }
        CHECK(&current_pool() == &own);
        // Another thread has its own current pool.
        ThreadPool* seen = nullptr;
        std::thread([&] { seen = &current_pool(); }).join();
        CHECK(seen == &process);
    }
    CHECK(&current_pool() == &process);
    set_num_threads(1);
}

TEST_CASE("a pool's workers see that pool as current, and nest serially on it") {
    set_num_threads(1);
    ThreadPool own(2);
    const PoolScope scope(own);
    std::atomic<int> wrong_pool{0}, nested_off_thread{0}, worker_tasks{0};
    own.parallel_for(16, [&](int64_t task, int w) {
        if (w != 0) ++worker_tasks;
        // The caller's first task holds the job open until the worker has taken one (or 10 s),
        // so the worker's side is really exercised.
        const auto t0 = std::chrono::steady_clock::now();
        while (task == 0 && worker_tasks == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10))
            std::this_thread::yield();
        if (&current_pool() != &own) ++wrong_pool;
        const std::thread::id me = std::this_thread::get_id();
        // The pool is busy with this job: the nested call runs on this thread, as worker 0.
        current_pool().parallel_for(3, [&](int64_t, int nw) {
            if (std::this_thread::get_id() != me || nw != 0) ++nested_off_thread;
        });
    });
    CHECK(worker_tasks > 0);
    CHECK(wrong_pool == 0);
    CHECK(nested_off_thread == 0);
}

TEST_CASE("parallel_range runs on the current pool") {
    set_num_threads(1);  // the process pool would run the range in one chunk, not as a job
    ThreadPool own(2);
    const PoolScope scope(own);
    std::atomic<int> chunks{0}, outside_job{0};
    parallel_range(64, 1, [&](int64_t, int64_t) {
        ++chunks;
        if (!own.busy()) ++outside_job;
    });
    CHECK(chunks == 2);
    CHECK(outside_job == 0);
}

TEST_CASE("tasks go to whichever thread is free: a stalled worker takes one task, the caller the rest") {
    ThreadPool pool(2);
    std::atomic<int> by_worker{0}, by_caller{0};
    std::atomic<bool> worker_started{false};
    // The first task a worker takes stalls it (as a thread whose core another process holds);
    // the caller must not wait for that thread's share but take every other task itself.
    pool.parallel_for(64, [&](int64_t, int w) {
        if (w != 0) {
            if (!worker_started.exchange(true)) std::this_thread::sleep_for(std::chrono::milliseconds(50));
            ++by_worker;
        } else {
            // Give the worker time to join so it really holds a task while the caller works.
            if (by_caller == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
            ++by_caller;
        }
    });
    CHECK(by_worker + by_caller == 64);
    if (worker_started) {
        CHECK(by_worker <= 2);   // the stalled task, and at most one more after it woke
        CHECK(by_caller >= 62);
    } else {
        MESSAGE("the worker never joined (machine busy): the caller ran all 64 tasks");
        CHECK(by_caller == 64);
    }
}

TEST_CASE("on cores another process keeps busy (no thread spins then), every job still completes") {
    // Spinning threads as busy as the machine has cores: the pool's threads are preempted, see
    // it, and switch to sleeping and yielding; a lost wake-up there would hang this test.
    std::atomic<bool> stop{false};
    std::vector<std::thread> busy;
    for (int i = 0; i < std::max(2, hardware_threads()); ++i)
        busy.emplace_back([&] {
            volatile uint64_t n = 0;
            while (!stop.load(std::memory_order_relaxed)) n = n + 1;
        });
    ThreadPool pool(2);
    std::vector<int64_t> slots;
    bool all_ok = true;
    // Long enough for the scheduler to preempt the pool's threads many times (slices are ms).
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
    for (int job = 0; all_ok && (job < 2000 || std::chrono::steady_clock::now() < end); ++job)
        all_ok = run_and_check(pool, 1 + job % 9, slots);
    stop = true;
    for (auto& t : busy) t.join();
    CHECK(all_ok);
}
