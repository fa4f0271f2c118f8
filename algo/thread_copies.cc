#include "algo/thread_copies.h"

#include <algorithm>
#include <utility>

#include "kernels/loss.h"

namespace bsac::algo {

int ThreadCopies::Add(kernels::ParamArena* params, kernels::Adam* opt,
                      kernels::ParamArena* target) {
  Net net;
  net.params = params;
  net.opt = opt;
  net.target = target;
  nets_.push_back(std::move(net));
  if (copies_ > 1) {
    nets_.back().copies.resize(copies_ - 1);
    CopyOriginal(nets_.back());
  }
  return static_cast<int>(nets_.size()) - 1;
}

void ThreadCopies::Prepare(int copies) {
  copies = std::max(1, copies);
  if (copies != copies_) {
    copies_ = copies;
    for (Net& net : nets_) {
      net.copies.assign(copies_ - 1, Copy{});
      if (copies_ > 1) CopyOriginal(net);
    }
  }
}

void ThreadCopies::CopyOriginal(Net& net) {
  // Const views: reading must not count as a change of the originals.
  const kernels::ParamArena& params = *net.params;
  for (Copy& c : net.copies) {
    c.params.assign(params.data(), params.data() + params.size());
    if (net.opt->config().max_grad_norm > 0.0) c.grad.assign(params.size(), 0.0f);
    if (net.target != nullptr) {
      const kernels::ParamArena& target = *net.target;
      c.target.assign(target.data(), target.data() + target.size());
    }
    c.opt = *net.opt;
  }
  Record(net);
}

void ThreadCopies::Record(Net& net) {
  net.params_generation = net.params->generation();
  net.target_generation = net.target != nullptr ? net.target->generation() : 0;
  net.opt_steps = net.opt->step_count();
  net.opt_lr = net.opt->config().lr;
  net.behind = false;
}

void ThreadCopies::Refresh() {
  if (copies_ == 1) return;
  for (Net& net : nets_) {
    // A checkpoint's load writes the values (a new generation) and the moments with the step
    // count; a write of moments alone, at the same step count, would go unnoticed (nothing
    // does that).
    const bool changed = net.behind || net.params->generation() != net.params_generation ||
                         (net.target != nullptr &&
                          net.target->generation() != net.target_generation) ||
                         net.opt->step_count() != net.opt_steps ||
                         net.opt->config().lr != net.opt_lr;
    if (changed) CopyOriginal(net);
  }
}

const float* ThreadCopies::Params(int net, int copy) const {
  const Net& n = nets_[net];
  return copy == 0 ? static_cast<const kernels::ParamArena&>(*n.params).data()
                   : n.copies[copy - 1].params.data();
}

const float* ThreadCopies::Target(int net, int copy) const {
  const Net& n = nets_[net];
  return copy == 0 ? static_cast<const kernels::ParamArena&>(*n.target).data()
                   : n.copies[copy - 1].target.data();
}

bool ThreadCopies::Step(ShardArena& arena, int net, float* const* parts, int num_parts,
                        bool with_target, float tau) {
  if (copies_ == 1) {
    Net& n = nets_[net];
    n.opt->StepSum(n.params->data(), n.params->grad(), parts, num_parts,
                   with_target ? n.target->data() : nullptr, tau, arena.Runner());
    return false;
  }
  const int ran = arena.ForEachSlot(
      copies_, [&](int copy) { StepCopy(net, copy, parts, num_parts, with_target, tau); }, true);
  Stepped(net, ran);
  return true;
}

void ThreadCopies::Polyak(ShardArena& arena, std::initializer_list<int> nets, float tau) {
  if (copies_ == 1) {
    for (int net : nets) {
      float* t = nets_[net].target->data();
      const float* p = nets_[net].params->data();
      arena.Ranges(nets_[net].target->size(), [&](int64_t from, int64_t to) {
        kernels::PolyakUpdate(t + from, p + from, to - from, tau);
      });
    }
    return;
  }
  const int ran = arena.ForEachSlot(
      copies_,
      [&](int copy) {
        for (int net : nets) PolyakCopy(net, copy, tau);
      },
      true);
  for (int net : nets) Stepped(net, ran);
}

void ThreadCopies::StepCopy(int net, int copy, float* const* parts, int num_parts,
                            bool with_target, float tau) {
  Net& n = nets_[net];
  if (copy == 0) {
    // The originals' gradient holds the update's sum, as on one thread (tests compare it with
    // PyTorch's); the other copies keep one only for clipping's norm.
    n.opt->StepSum(n.params->data(), n.params->grad(), parts, num_parts,
                   with_target ? n.target->data() : nullptr, tau, {}, false);
    return;
  }
  Copy& c = n.copies[copy - 1];
  c.opt.StepSum(c.params.data(), c.grad.empty() ? nullptr : c.grad.data(), parts, num_parts,
                with_target ? c.target.data() : nullptr, tau, {}, false);
}

void ThreadCopies::PolyakCopy(int net, int copy, float tau) {
  Net& n = nets_[net];
  if (copy == 0) {
    kernels::PolyakUpdate(n.target->data(), n.params->data(), n.target->size(), tau);
    return;
  }
  Copy& c = n.copies[copy - 1];
  kernels::PolyakUpdate(c.target.data(), c.params.data(), static_cast<int64_t>(c.target.size()),
                        tau);
}

void ThreadCopies::Stepped(int net, int ran) {
  Net& n = nets_[net];
  if (ran < copies_) {
    n.behind = true;
  } else if (!n.behind) {
    Record(n);
  }
}

}  // namespace bsac::algo
