// All parameters of a network (or of several) in one allocation, with named views.
//
// Values and gradients are two flat float arrays of the same layout, so an optimiser is one loop
// over everything (llm.c's habit). Each view starts on a 64-byte boundary; the padding between
// views is zero and stays zero (its gradient is zero).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace bsac::kernels {

class ParamArena {
 public:
  struct View {
    std::string name;          // e.g. "actor/hip/layer0/weight"
    std::vector<int> shape;    // e.g. {256, 14}: [out, in] for a weight
    int64_t offset = 0;        // in floats, from data()
    int64_t size = 0;          // product of shape
  };

  ParamArena();
  ParamArena(ParamArena&& other) noexcept;
  ParamArena& operator=(ParamArena&& other) noexcept;

  // Declares a tensor; returns its index. Only before Allocate(). Names must be unique.
  int Add(const std::string& name, std::vector<int> shape);
  // Allocates values and gradients, zeroed. After it, no more Add().
  void Allocate();

  bool allocated() const { return data_ != nullptr; }
  int64_t size() const { return size_; }  // floats, padding included
  // Non-const access to the values counts as a change (generation() below).
  float* data() {
    Touch();
    return data_.get();
  }
  const float* data() const { return data_.get(); }
  float* grad() { return grad_.get(); }
  const float* grad() const { return grad_.get(); }

  const std::vector<View>& views() const { return views_; }
  // Index of the view named `name`; throws std::out_of_range naming it when absent.
  int Find(const std::string& name) const;
  float* Param(int index) {
    Touch();
    return data_.get() + views_[index].offset;
  }
  const float* Param(int index) const { return data_.get() + views_[index].offset; }
  float* Grad(int index) { return grad_.get() + views_[index].offset; }

  void ZeroGrad();
  // Copies values from an arena of identical layout (e.g. a network into its target).
  void CopyValuesFrom(const ParamArena& other);

  // A number that changes whenever the values may have changed: at every non-const access to
  // them (data(), Param(), CopyValuesFrom, Allocate, a move), and that no other arena ever had.
  // A reader keeps what it derived from the values (the actor's batch-1 column copies) while
  // the generation stays the one it derived them at; writers must hold no value pointer across
  // such a reader's calls (take it again, through data(), for each write).
  uint64_t generation() const { return generation_.load(std::memory_order_relaxed); }

 private:
  struct Free {
    void operator()(float* p) const;
  };
  void Touch();

  std::vector<View> views_;
  int64_t size_ = 0;
  std::unique_ptr<float[], Free> data_;
  std::unique_ptr<float[], Free> grad_;
  std::atomic<uint64_t> generation_;
};

}  // namespace bsac::kernels
