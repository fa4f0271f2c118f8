#include "kernels/param_arena.h"

#include <sys/mman.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace bsac::kernels {
namespace {

constexpr int64_t kAlignFloats = 16;  // 64 bytes

// Arenas of kHugeMin bytes or more start on a 2 MB boundary, are rounded up to whole 2 MB and
// are marked for transparent huge pages (Debian's kernels run them in "madvise" mode, which
// grants them only on request). Only the bytes in use are zeroed: without huge pages the
// rounding then commits no memory. A batch-1 actor forward streams every weight once; on 4 KB
// pages its 0.8-3.3 MB cost a TLB miss every 4 KB and, where physical pages collide in the
// L2's sets, evictions (measured: docs/bench-log/).
constexpr size_t kHugePage = size_t{2} << 20, kHugeMin = size_t{256} << 10;

float* AllocateZeroed(int64_t n) {
  size_t used = static_cast<size_t>((n + kAlignFloats - 1) / kAlignFloats * kAlignFloats) *
                sizeof(float);
  if (used == 0) used = 64;
  const bool huge = used >= kHugeMin;
  const size_t bytes = huge ? (used + kHugePage - 1) / kHugePage * kHugePage : used;
  auto* p = static_cast<float*>(std::aligned_alloc(huge ? kHugePage : 64, bytes));
  if (p == nullptr) throw std::bad_alloc();
  // Advice only: where huge pages are off or exhausted the arena stays on small pages.
  if (huge) madvise(p, bytes, MADV_HUGEPAGE);
  std::memset(p, 0, used);
  return p;
}

// Generations of every arena come from one counter, so no two arenas share one.
std::atomic<uint64_t> g_generations{0};
uint64_t NextGeneration() { return g_generations.fetch_add(1, std::memory_order_relaxed) + 1; }

}  // namespace

void ParamArena::Free::operator()(float* p) const { std::free(p); }

ParamArena::ParamArena() : generation_(NextGeneration()) {}

ParamArena::ParamArena(ParamArena&& other) noexcept
    : views_(std::move(other.views_)),
      size_(other.size_),
      data_(std::move(other.data_)),
      grad_(std::move(other.grad_)),
      generation_(NextGeneration()) {
  other.size_ = 0;
  other.Touch();
}

ParamArena& ParamArena::operator=(ParamArena&& other) noexcept {
  views_ = std::move(other.views_);
  size_ = other.size_;
  data_ = std::move(other.data_);
  grad_ = std::move(other.grad_);
  other.size_ = 0;
  Touch();
  other.Touch();
  return *this;
}

void ParamArena::Touch() { generation_.store(NextGeneration(), std::memory_order_relaxed); }

int ParamArena::Add(const std::string& name, std::vector<int> shape) {
  if (allocated()) throw std::logic_error("ParamArena::Add(" + name + ") after Allocate()");
  for (const auto& v : views_) {
    if (v.name == name) throw std::invalid_argument("duplicate parameter name: " + name);
  }
  int64_t n = 1;
  for (int d : shape) {
    if (d <= 0) throw std::invalid_argument("parameter " + name + " has a non-positive dimension");
    n *= d;
  }
  View view{name, std::move(shape), size_, n};
  size_ += (n + kAlignFloats - 1) / kAlignFloats * kAlignFloats;
  views_.push_back(std::move(view));
  return static_cast<int>(views_.size()) - 1;
}

void ParamArena::Allocate() {
  if (allocated()) throw std::logic_error("ParamArena::Allocate() called twice");
  data_.reset(AllocateZeroed(size_));
  grad_.reset(AllocateZeroed(size_));
  Touch();
}

int ParamArena::Find(const std::string& name) const {
  for (size_t i = 0; i < views_.size(); ++i) {
    if (views_[i].name == name) return static_cast<int>(i);
  }
  throw std::out_of_range("no parameter named " + name);
}

void ParamArena::ZeroGrad() { std::memset(grad_.get(), 0, static_cast<size_t>(size_) * sizeof(float)); }

void ParamArena::CopyValuesFrom(const ParamArena& other) {
  if (other.size_ != size_ || other.views_.size() != views_.size()) {
    throw std::invalid_argument("ParamArena::CopyValuesFrom: layouts differ");
  }
  std::memcpy(data_.get(), other.data_.get(), static_cast<size_t>(size_) * sizeof(float));
  Touch();
}

}  // namespace bsac::kernels
