// Per-thread copies of a learner's trained parameters, their optimiser state and their target
// networks, for updates that run their shards on several threads.
//
// Split by ranges over the threads, the per-parameter pass (gradient sum, Adam, Polyak) has
// each thread write lines that the other core read in the forward passes just before, and the
// next forward then reads the half of the weights that the other core wrote: every parameter's
// line crosses between the cores twice per step. Where a crossing is slow (VMs measured at
// 450-650 ns per round trip, bench/README.md) that costs more than the pass's arithmetic. With a
// copy per thread, each thread steps every parameter of its own copy from the shards' gradients
// (the only data that crosses) and its shards read only that copy. Every copy runs the same
// operations in the same order on the same gradients, so the copies stay bit-identical and the
// result does not depend on the thread count.
//
// Copy 0 is the learner's own arenas and optimisers (what checkpoints, Act and tests see);
// copies 1.. are private. A change to an original made outside Step (a checkpoint's load, a
// test's write) is noticed by its arena's generation and copied to the others at Refresh.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <vector>

#include "algo/shard_arena.h"
#include "kernels/adam.h"
#include "kernels/aligned.h"
#include "kernels/param_arena.h"

namespace bsac::algo {

class ThreadCopies {
 public:
  // A trained network: its parameters, its optimiser and its target network (may be null).
  // Returns its index. The pointers must outlive this object.
  int Add(kernels::ParamArena* params, kernels::Adam* opt, kernels::ParamArena* target);
  // Before an update: keeps `copies` copies of every network (1: the originals only; a learner
  // asks for one per thread that runs a shard).
  void Prepare(int copies);
  int copies() const { return copies_; }
  // The copy the thread in `slot` (ShardArena::Slot) reads: its own, or the originals.
  int For(int slot) const { return slot < copies_ ? slot : 0; }

  const float* Params(int net, int copy) const;
  const float* Target(int net, int copy) const;
  // One optimiser step of `net` on the sum of parts[0..num_parts) (Adam::StepSum), with its
  // target's Polyak step toward the new parameters when `with_target`. With copies, every
  // thread steps its own at once (arena.ForEachSlot; while the arena's governor prefers one
  // thread, the originals alone, the others copied again at the next Refresh) and the parts are
  // left as they are: returns true, and the caller zeroes them before their next backward.
  // Without, the originals step by ranges over the arena's threads and the parts come back
  // zeroed: returns false.
  bool Step(ShardArena& arena, int net, float* const* parts, int num_parts, bool with_target,
            float tau);
  // target = (1 - tau) target + tau params for each of `nets`, on every copy as in Step.
  void Polyak(ShardArena& arena, std::initializer_list<int> nets, float tau);
  // Before a parallel pass: copies every original that changed since its last step on every
  // copy (values, targets, step count, learning rate) to the others.
  void Refresh();

 private:
  struct Copy {
    kernels::AlignedFloats params, grad, target;  // grad: with clipping only
    kernels::Adam opt;
  };
  struct Net {
    kernels::ParamArena* params = nullptr;
    kernels::Adam* opt = nullptr;
    kernels::ParamArena* target = nullptr;
    uint64_t params_generation = 0, target_generation = 0;
    int64_t opt_steps = -1;
    double opt_lr = 0;
    bool behind = false;  // copies 1.. missed a step of the originals
    std::vector<Copy> copies;  // copies 1.. (index copy - 1)
  };
  void CopyOriginal(Net& net);
  void Record(Net& net);
  void StepCopy(int net, int copy, float* const* parts, int num_parts, bool with_target,
                float tau);
  void PolyakCopy(int net, int copy, float tau);
  // After a step of `net` on `ran` copies: with all of them the originals' state is every
  // copy's; with fewer the others are behind.
  void Stepped(int net, int ran);

  int copies_ = 1;
  std::vector<Net> nets_;
};

}  // namespace bsac::algo
