// Dev-only timer of Pinocchio's C++ kernels on one URDF, for tools/pin_bench.sh.
// Built by tools/setup_venv.sh against the `pin` wheel into .venv/pin_timings.
//
//   pin_timings URDF     prints `model ...`, then `<kernel>_ns <median ns per call>` lines
//
// Each kernel is called in 31 batches of 2000 calls on one reused Data; the median batch's
// mean time per call is printed, as `softgrasp bench` does. The model is built with
// <mimic> honoured (Pinocchio's mimic = true), fixed base.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <vector>

namespace pin = pinocchio;

// Median over `batches` of the mean ns of `calls` calls of `kernel`.
template <class Kernel>
static double median_ns(Kernel kernel, int calls = 2000, int batches = 31) {
  std::vector<double> per_call;
  per_call.reserve(batches);
  for (int b = 0; b < batches; ++b) {
    const auto start = std::chrono::steady_clock::now();
    for (int c = 0; c < calls; ++c) kernel();
    const auto stop = std::chrono::steady_clock::now();
    per_call.push_back(std::chrono::duration<double, std::nano>(stop - start).count() / calls);
  }
  std::sort(per_call.begin(), per_call.end());
  return per_call[per_call.size() / 2];
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: pin_timings URDF\n";
    return 2;
  }
  pin::Model model;
  pin::urdf::buildModel(argv[1], model, false, true);
  pin::Data data(model);
  // Positions uniform in [-1, 1] (limits ignored), v, a, tau from Eigen's unseeded Random.
  const Eigen::VectorXd lo = -Eigen::VectorXd::Ones(model.nq), hi = Eigen::VectorXd::Ones(model.nq);
  const Eigen::VectorXd q = pin::randomConfiguration(model, lo, hi);
  const Eigen::VectorXd v = Eigen::VectorXd::Random(model.nv);
  const Eigen::VectorXd a = Eigen::VectorXd::Random(model.nv);
  const Eigen::VectorXd tau = Eigen::VectorXd::Random(model.nv);
  std::cout << "model " << argv[1] << " nq=" << model.nq << " nv=" << model.nv << std::endl;
  std::cout << "fk_ns " << median_ns([&] { pin::forwardKinematics(model, data, q); }) << std::endl;
  std::cout << "rnea_ns " << median_ns([&] { pin::rnea(model, data, q, v, a); }) << std::endl;
  std::cout << "crba_ns "
            << median_ns([&] { pin::crba(model, data, q, pin::Convention::WORLD); }) << std::endl;
  // Pinocchio 4.1's aba refuses models with mimic joints ("This algorithm does not support
  // Joint Mimic type"; without its checks it crashes): not timed there.
  if (model.mimicking_joints.empty())
    std::cout << "aba_ns "
              << median_ns([&] { pin::aba(model, data, q, v, tau, pin::Convention::WORLD); })
              << std::endl;
  else
    std::cout << "aba_ns unsupported (mimic joints)" << std::endl;
  std::cout << "jacobians_ns " << median_ns([&] { pin::computeJointJacobians(model, data, q); })
            << std::endl;
  return 0;
}
