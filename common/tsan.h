// ThreadSanitizer annotations for oneTBB parallel regions.
//
// oneTBB's scheduler is Debian's prebuilt library, not instrumented: TSan does not see that a
// task starts after the code that spawned it, nor that the caller resumes after every task has
// finished, and it reports oneTBB's own task bookkeeping (compiled from its headers) and the
// closures our code hands to it as races. A ForkJoin around a region tells TSan what oneTBB
// guarantees: happens-before edges from the spawn to every task and from every task to the
// join, and, on the spawning thread, no tracking of accesses between the spawn and the join
// outside our task bodies (that is oneTBB's code). Inside the task bodies everything is
// tracked, and the tasks stay unordered among themselves, so races between tasks are reported.
// Without TSan every call is empty. Header-only and dependency-free: every room may include it.
#pragma once

#if defined(__SANITIZE_THREAD__)
#define BSAC_UNDER_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define BSAC_UNDER_TSAN 1
#endif
#endif

#ifdef BSAC_UNDER_TSAN
extern "C" {
void __tsan_acquire(void* addr);
void __tsan_release(void* addr);
void AnnotateIgnoreReadsBegin(const char* file, int line);
void AnnotateIgnoreReadsEnd(const char* file, int line);
void AnnotateIgnoreWritesBegin(const char* file, int line);
void AnnotateIgnoreWritesEnd(const char* file, int line);
}
#endif

namespace bsac {

#ifdef BSAC_UNDER_TSAN
inline constexpr bool kUnderTsan = true;
#else
inline constexpr bool kUnderTsan = false;
#endif

class ForkJoin {
 public:
  // Just before the region (or call Fork again before more tasks are spawned).
  ForkJoin() { Fork(); }
  ForkJoin(const ForkJoin&) = delete;
  ForkJoin& operator=(const ForkJoin&) = delete;
  void Fork() { Release(&fork_); }
  // Just before a parallel region or a batch of enqueued tasks: stops tracking this thread
  // (oneTBB's code) until its first task body, Joined or Spawned.
  void Spawning() {
    if constexpr (!kUnderTsan) return;
    saved_ = Depth();
    Ignore(true, 1);
  }
  // First and last thing in each task body.
  void TaskBegins() {
    if constexpr (!kUnderTsan) return;
    if (Depth() > 0) Ignore(false, -1);
    Acquire(&fork_);
  }
  void TaskEnds() {
    if constexpr (!kUnderTsan) return;
    Release(&join_);
    if (Depth() < 0) Ignore(true, 1);
  }
  // After enqueueing tasks that this thread does not wait for (it called Spawning).
  void Spawned() {
    if constexpr (!kUnderTsan) return;
    if (Depth() > 0) Ignore(false, saved_);
    Depth() = saved_;
  }
  // After the region returns, on the thread that called Spawning.
  void Joined() {
    if constexpr (!kUnderTsan) return;
    if (Depth() > 0) Ignore(false, saved_);
    Depth() = saved_;
    Acquire(&join_);
  }

 private:
#ifdef BSAC_UNDER_TSAN
  static void Acquire(char* token) { __tsan_acquire(token); }
  static void Release(char* token) { __tsan_release(token); }
  // > 0: this thread is not tracked (in oneTBB's part of a region it spawned); < 0: it runs a
  // task body of a region it spawned (tracked) and returns to oneTBB after it; 0: neither.
  static int& Depth() {
    thread_local int depth = 0;
    return depth;
  }
  static void Ignore(bool on, int depth) {
    if (on) {
      AnnotateIgnoreReadsBegin(__FILE__, __LINE__);
      AnnotateIgnoreWritesBegin(__FILE__, __LINE__);
    } else {
      AnnotateIgnoreReadsEnd(__FILE__, __LINE__);
      AnnotateIgnoreWritesEnd(__FILE__, __LINE__);
    }
    Depth() = depth;
  }
#else
  static void Acquire(char*) {}
  static void Release(char*) {}
  static int& Depth() {
    thread_local int unused = 0;
    return unused;
  }
  static void Ignore(bool, int) {}
#endif
  int saved_ = 0;
  char fork_ = 0, join_ = 0;
};

}  // namespace bsac
