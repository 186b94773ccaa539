// A parallel for over the entries of a batch, shared by the batch entry points.
//
//   MIN_POSES_PER_THREAD, MIN_SOLUTIONS_PER_THREAD   the least part a thread takes
//   int  default_threads()                  ARMANGLE_THREADS, else the CPUs this process may
//                                           use (its affinity mask); read once
//   int  thread_count(threads, "fn")        threads as given, 0 -> default_threads();
//                                           ValueError for a negative count
//   void parallel_for(n, threads, min_per_thread, run)
//                                           run(first, stop) over contiguous parts of [0, n)
//
// parallel_for cuts [0, n) into w = min(threads, n / min_per_thread) contiguous parts (one
// part when w < 2) at n * k / w, k = 0..w; the calling thread runs the first part and one
// std::thread each of the others (a thread costs ~15-40 us to start and join: see
// cpp/README.md for why there is no pool). Every part runs to its end; the first exception of
// the lowest part is then rethrown in the calling thread. The kernels compute every entry on
// its own, writing only that entry's outputs, so the result is the same, bit for bit, for any
// count and any cut. Call it with the GIL released: run() must not touch Python objects.
#pragma once

#include <sched.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "view.hpp"

namespace armangle::parallel {

// The least work of one thread: a batch of fewer than twice this runs in the calling thread
// alone. A thread costs ~25 us to start and join (measured on the development machine, 2
// cores), so that a part of the least size spends a few per cent on its thread:
// * feasible sets, limit avoidance, capability values: ~5-10 us a pose, 100 poses;
// * IK: ~0.2 us a solution (an entry times its GCs), 2,000 solutions.
constexpr idx MIN_POSES_PER_THREAD = 100;
constexpr idx MIN_SOLUTIONS_PER_THREAD = 2000;

namespace detail {

inline int read_default_threads() {
    if (const char* env = std::getenv("ARMANGLE_THREADS")) {
        char* end = nullptr;
        const long v = std::strtol(env, &end, 10);
        if (end != env && *end == '\0' && v > 0) return static_cast<int>(std::min<long>(v, 1 << 16));
    }
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof(set), &set) == 0) {
        const int n = CPU_COUNT(&set);
        if (n > 0) return n;
    }
    const unsigned hw = std::thread::hardware_concurrency();
    return hw > 0 ? static_cast<int>(hw) : 1;
}

}  // namespace detail

// The default thread count: ARMANGLE_THREADS if it is a positive integer, else the CPUs of
// this process's affinity mask, else the hardware's; read at the first call (module import).
inline int default_threads() {
    static const int n = detail::read_default_threads();
    return n;
}

// The count a caller asked for: 0 is the default; a negative count raises ValueError.
inline int thread_count(long long threads, const char* fn) {
    if (threads < 0)
        throw std::invalid_argument(std::string(fn) + ": threads must be at least 0 (0: the default, " +
                                    std::to_string(default_threads()) + "), got " + std::to_string(threads));
    if (threads == 0) return default_threads();
    return static_cast<int>(std::min<long long>(threads, 1 << 16));
}

// run(first, stop) over contiguous parts of [0, n) in up to `threads` threads (header).
template <class F>
void parallel_for(idx n, int threads, idx min_per_thread, const F& run) {
    const idx workers = std::min<idx>(std::max(threads, 1), n / std::max<idx>(min_per_thread, 1));
    if (workers < 2) {
        if (n > 0) run(idx{0}, n);
        return;
    }
    std::vector<idx> cut(static_cast<std::size_t>(workers + 1));
    for (idx k = 0; k <= workers; ++k) cut[static_cast<std::size_t>(k)] = n * k / workers;
    std::vector<std::exception_ptr> error(static_cast<std::size_t>(workers));
    auto part = [&](idx k) {
        try {
            run(cut[static_cast<std::size_t>(k)], cut[static_cast<std::size_t>(k + 1)]);
        } catch (...) {
            error[static_cast<std::size_t>(k)] = std::current_exception();
        }
    };
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(workers - 1));
    idx started = 1;
    try {
        for (; started < workers; ++started) pool.emplace_back(part, started);
    } catch (const std::system_error&) {
        // No more threads to be had: the parts not started run here, after the first.
    }
    part(0);
    for (idx k = started; k < workers; ++k) part(k);
    for (std::thread& t : pool) t.join();
    for (const std::exception_ptr& e : error)
        if (e) std::rethrow_exception(e);
}

}  // namespace armangle::parallel
