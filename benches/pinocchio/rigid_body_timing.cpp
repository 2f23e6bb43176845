// Times Pinocchio's RNEA, CRBA, ABA and CRBA + nonLinearEffects (M and the bias C q' + G, as
// our `mass_and_bias`) on a robot, as benches/rigid_body.rs times ours. Built header-only
// (no precompiled template instantiations) by benches/pinocchio/compare.sh, once with g++ and
// once with clang++, both -O3 -march=native -DNDEBUG; docs/performance.md has the figures.
//
//   rigid_body_timing MODEL.txt
//
// MODEL.txt is a Pinocchio model saved with `pin.Model.saveToText` after building it from
// the robot's URDF and setting gravity and armature (the wheel ships no urdfdom headers, so
// the program reads Pinocchio's own serialization instead of parsing URDF).
// Prints, per algorithm, the median over 31 batches of the time per call in ns.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

template <class F>
static double median_ns(F &&f) {
  using clock = std::chrono::steady_clock;
  const int per_batch = 20000;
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
  // A fixed pseudo-random state in [-2, 2].
  unsigned s = 7;
  auto rnd = [&s] { s = s * 1103515245u + 12345u; return 4.0 * ((s >> 8) & 0xffff) / 65535.0 - 2.0; };
  Eigen::VectorXd q(model.nq), v(model.nv), a(model.nv), tau(model.nv);
  for (int i = 0; i < model.nv; ++i) { q[i] = rnd(); v[i] = rnd(); a[i] = rnd(); tau[i] = rnd(); }
  volatile double sink = 0;
  double t_rnea = median_ns([&] { sink = sink + pinocchio::rnea(model, data, q, v, a)[0]; });
  double t_crba = median_ns([&] { sink = sink + pinocchio::crba(model, data, q)(0, 0); });
  double t_aba = median_ns([&] { sink = sink + pinocchio::aba(model, data, q, v, tau)[0]; });
  // crba fills the upper triangle of M (as Pinocchio returns it); nonLinearEffects is
  // C(q, v) v + G(q).
  double t_mb = median_ns([&] {
    sink = sink + pinocchio::crba(model, data, q)(0, 0) +
           pinocchio::nonLinearEffects(model, data, q, v)[0];
  });
  std::printf("rnea %.1f\ncrba %.1f\naba %.1f\nmass_and_bias %.1f\n", t_rnea, t_crba, t_aba,
              t_mb);
  return 0;
}
