#include "kernels/param_arena.h"

#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace bsac::kernels {
namespace {

constexpr int64_t kAlignFloats = 16;  // 64 bytes

float* AllocateZeroed(int64_t n) {
  const size_t bytes = static_cast<size_t>((n + kAlignFloats - 1) / kAlignFloats * kAlignFloats) *
                       sizeof(float);
  auto* p = static_cast<float*>(std::aligned_alloc(64, bytes == 0 ? 64 : bytes));
  if (p == nullptr) throw std::bad_alloc();
  std::memset(p, 0, bytes == 0 ? 64 : bytes);
  return p;
}

}  // namespace

void ParamArena::Free::operator()(float* p) const { std::free(p); }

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
}

}  // namespace bsac::kernels
