// The hot-path kernels allocate nothing through Eigen. Built against kernels_checked (the kernels
// compiled with assertions on), where Eigen's EIGEN_RUNTIME_NO_MALLOC check aborts on any heap
// allocation while set_is_malloc_allowed(false) is in force.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include "kernels/activation.h"
#include "kernels/adam.h"
#include "kernels/dense.h"
#include "kernels/loss.h"
#include "kernels/tanh_gaussian.h"
#include "tests/support/numeric.h"

namespace bsac::kernels {
namespace {

using bsac::testing::RandomFloats;

TEST(NoMalloc, TheCheckIsArmed) {
  // If the check were compiled out this would not die, and the test below would prove nothing.
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::VectorXf v(1000);
        v.setZero();
      },
      "");
}

TEST(NoMalloc, ForwardBackwardAndAdamAllocateNothing) {
  const int n = 32, k = 20, batch = 16, a = 3;
  const auto w = RandomFloats(n * k, 1), b = RandomFloats(n, 2), x = RandomFloats(k * batch, 3),
             obs = RandomFloats(batch * k, 4), noise = RandomFloats(a * batch, 5),
             target = RandomFloats(n * batch, 6);
  std::vector<float> y(n * batch), dx(k * batch), dw(n * k), db(n), act(a * batch),
      pre(a * batch), logp(batch), dm(a * batch), dls(a * batch), params(w), grad(w.size());
  Adam adam(static_cast<int64_t>(params.size()), AdamConfig{});

  Eigen::internal::set_is_malloc_allowed(false);
  StateProjectionForward(y.data(), w.data(), b.data(), obs.data(), n, k, batch);
  DenseForward(y.data(), w.data(), b.data(), x.data(), n, k, batch);
  ReluForward(y.data(), y.data(), n * batch);
  TanhGaussianForward(act.data(), pre.data(), logp.data(), y.data(), y.data() + a * batch,
                      noise.data(), a, batch);
  TanhGaussianBackward(dm.data(), dls.data(), act.data(), logp.data(), act.data(),
                       y.data() + a * batch, noise.data(), a, batch);
  MseLoss(y.data(), y.data(), target.data(), n * batch);
  ReluBackward(y.data(), y.data(), y.data(), n * batch);
  DenseBackward(dx.data(), dw.data(), db.data(), y.data(), w.data(), x.data(), n, k, batch);
  StateProjectionBackward(dw.data(), db.data(), y.data(), obs.data(), n, k, batch);
  adam.Step(params.data(), dw.data());
  PolyakUpdate(params.data(), w.data(), n * k, 0.005f);
  Eigen::internal::set_is_malloc_allowed(true);
  SUCCEED();
}

}  // namespace
}  // namespace bsac::kernels
