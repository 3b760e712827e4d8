// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

/// A minimal C++20 coroutine task (private to the growth layer): lazily
/// started, awaited by at most one parent, whose exception travels to the
/// awaiting parent (or to the driver of the outermost task). What lets a
/// growth be written as the plain loop of physics.md §6 and still be held in
/// flight by an engine with many growths: a placed collision's run is awaited,
/// and the engine resumes the growth when the run has ended.

#include <coroutine>
#include <exception>
#include <optional>
#include <utility>

namespace dustgrow::detail {

template <class T>
class Task {
public:
    struct promise_type {
        std::optional<T> value;
        std::exception_ptr error;
        std::coroutine_handle<> continuation;

        Task get_return_object() {
            return Task(std::coroutine_handle<promise_type>::from_promise(*this));
        }
        std::suspend_always initial_suspend() noexcept { return {}; }
        struct FinalAwaiter {
            bool await_ready() noexcept { return false; }
            std::coroutine_handle<> await_suspend(std::coroutine_handle<promise_type> h) noexcept {
                const std::coroutine_handle<> next = h.promise().continuation;
                return next ? next : std::noop_coroutine();
            }
            void await_resume() noexcept {}
        };
        FinalAwaiter final_suspend() noexcept { return {}; }
        void return_value(T v) { value.emplace(std::move(v)); }
        void unhandled_exception() { error = std::current_exception(); }
    };

    Task(Task&& other) noexcept
        : handle_(std::exchange(other.handle_, {})) {}
    Task& operator=(Task&& other) noexcept {
        if (this != &other) {
            destroy();
            handle_ = std::exchange(other.handle_, {});
        }
        return *this;
    }
    Task(const Task&) = delete;
    Task& operator=(const Task&) = delete;
    ~Task() { destroy(); }

    // Awaited by a parent coroutine: runs to its end (or to a suspension
    // further down, after which the driver resumes the chain), then the
    // parent continues with the value.
    bool await_ready() const noexcept { return false; }
    std::coroutine_handle<> await_suspend(std::coroutine_handle<> parent) noexcept {
        handle_.promise().continuation = parent;
        return handle_;
    }
    T await_resume() { return take(); }

    // Driven as the outermost task.
    void start() { handle_.resume(); }
    bool done() const { return handle_.done(); }
    /// The value, or the exception the task ended with, rethrown.
    T take() {
        promise_type& p = handle_.promise();
        if (p.error) {
            std::rethrow_exception(p.error);
        }
        return std::move(*p.value);
    }

private:
    explicit Task(std::coroutine_handle<promise_type> handle)
        : handle_(handle) {}
    void destroy() {
        if (handle_) {
            handle_.destroy();
        }
    }
    std::coroutine_handle<promise_type> handle_;
};

} // namespace dustgrow::detail
