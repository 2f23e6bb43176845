// Times Pinocchio's ABA and its analytical derivatives (computeABADerivatives: q̈, ∂q̈/∂q,
// ∂q̈/∂q̇ and M⁻¹) on a model, as benches/rigid_body.rs times ours ("aba", "aba derivatives").
// Built and run by benches/pinocchio/derivatives.sh.
//
//   aba_derivatives_timing MODEL.txt
//
// MODEL.txt is a Pinocchio model saved with `pin.Model.saveToText` after building it from
// the robot's URDF and setting gravity and armature. Prints, per algorithm, the median over
// 31 batches of the time per call in ns.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

template <class F>
static double median_ns(F &&f) {
  using clock = std::chrono::steady_clock;
  const int per_batch = 5000;
  std::vector<double> batches;
  for (int b = 0; b < 31; ++b) {
    auto t0 = clock::now();
    for (int i = 0; i < per_batch; ++i) f();
    auto t1 = clock::now();
    batches.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / per_batch);
  }
  std::sort(batches.begin(), batches.end());
  return batches[batches.size() / 2];
}

int main(int argc, char **argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s MODEL.txt\n", argv[0]);
    return 2;
  }
  pinocchio::Model model;
  model.loadFromText(argv[1]);
  pinocchio::Data data(model);
  // A fixed pseudo-random state in [-2, 2], as rigid_body_timing.cpp draws it.
  unsigned s = 7;
  auto rnd = [&s] { s = s * 1103515245u + 12345u; return 4.0 * ((s >> 8) & 0xffff) / 65535.0 - 2.0; };
  Eigen::VectorXd q(model.nq), v(model.nv), tau(model.nv);
  for (int i = 0; i < model.nv; ++i) { q[i] = rnd(); v[i] = rnd(); tau[i] = rnd(); }
  volatile double sink = 0;
  double t_aba = median_ns([&] { sink = sink + pinocchio::aba(model, data, q, v, tau)[0]; });
  double t_der = median_ns([&] {
    pinocchio::computeABADerivatives(model, data, q, v, tau);
    sink = sink + data.ddq_dq(0, 0) + data.Minv(0, 0);
  });
  std::printf("aba %.1f\naba_derivatives %.1f\n", t_aba, t_der);
  return 0;
}
