// Fork/join edges for ThreadSanitizer around oneTBB parallel regions.
//
// oneTBB's scheduler is Debian's prebuilt library, not instrumented: TSan does not see that a
// task starts after the code that spawned it, nor that the caller resumes after every task has
// finished, and reports those accesses as races. A ForkJoin tells it so. The tasks stay
// unordered among themselves, so races between tasks are still found. Without TSan every call
// is empty. Header-only and dependency-free, so that every room may include it.
#pragma once

#if defined(__SANITIZE_THREAD__)
#define BSAC_UNDER_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define BSAC_UNDER_TSAN 1
#endif
#endif

#ifdef BSAC_UNDER_TSAN
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace bsac {

class ForkJoin {
 public:
  // Construct just before the tasks are spawned (or call Fork again before more are).
  ForkJoin() { Fork(); }
  void Fork() { Release(&fork_); }
  ForkJoin(const ForkJoin&) = delete;
  ForkJoin& operator=(const ForkJoin&) = delete;
  // First and last thing in each task.
  void TaskBegins() { Acquire(&fork_); }
  void TaskEnds() { Release(&join_); }
  // After the parallel region returns.
  void Joined() { Acquire(&join_); }

 private:
#ifdef BSAC_UNDER_TSAN
  static void Acquire(char* token) { __tsan_acquire(token); }
  static void Release(char* token) { __tsan_release(token); }
#else
  static void Acquire(char*) {}
  static void Release(char*) {}
#endif
  char fork_ = 0, join_ = 0;
};

}  // namespace bsac
