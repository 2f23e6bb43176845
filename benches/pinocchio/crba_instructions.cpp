// A driver for instruction counts (valgrind --tool=callgrind), not a timing: calls one of
// Pinocchio's RNEA, CRBA, ABA or CRBA + nonLinearEffects K times at the state of
// rigid_body_timing.cpp and exits, so that the difference of the counts at two K over the
// difference of the K is the cost of one call. Built header-only like rigid_body_timing.cpp
// by benches/pinocchio/crba_instructions.sh, which runs it beside benches/crba_instructions.rs.
//
//   crba_instructions MODEL.txt ALGORITHM K     (ALGORITHM: rnea crba aba mass_and_bias)
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

int main(int argc, char **argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s MODEL.txt ALGORITHM K\n", argv[0]);
    return 2;
  }
  pinocchio::Model model;
  model.loadFromText(argv[1]);
  pinocchio::Data data(model);
  const char *alg = argv[2];
  const long k = std::atol(argv[3]);
  unsigned s = 7;
  auto rnd = [&s] { s = s * 1103515245u + 12345u; return 4.0 * ((s >> 8) & 0xffff) / 65535.0 - 2.0; };
  Eigen::VectorXd q(model.nq), v(model.nv), a(model.nv), tau(model.nv);
  for (int i = 0; i < model.nv; ++i) { q[i] = rnd(); v[i] = rnd(); a[i] = rnd(); tau[i] = rnd(); }
  volatile double sink = 0;
  if (!std::strcmp(alg, "rnea")) {
    for (long i = 0; i < k; ++i) sink = sink + pinocchio::rnea(model, data, q, v, a)[0];
  } else if (!std::strcmp(alg, "crba")) {
    for (long i = 0; i < k; ++i) sink = sink + pinocchio::crba(model, data, q)(0, 0);
  } else if (!std::strcmp(alg, "aba")) {
    for (long i = 0; i < k; ++i) sink = sink + pinocchio::aba(model, data, q, v, tau)[0];
  } else if (!std::strcmp(alg, "mass_and_bias")) {
    for (long i = 0; i < k; ++i)
      sink = sink + pinocchio::crba(model, data, q)(0, 0) +
             pinocchio::nonLinearEffects(model, data, q, v)[0];
  } else {
    std::fprintf(stderr, "unknown algorithm %s\n", alg);
    return 2;
  }
  std::printf("%g\n", (double)sink);
  return 0;
}
