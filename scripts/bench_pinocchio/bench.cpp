// Timing of Pinocchio's C++ algorithms on a URDF with a free-flyer root: the baseline the Rust
// `dynamics` crate is compared with. Built and run by scripts/bench_pinocchio.sh, which says which
// compiler flags were used.
//
//   bench URDF [STATES] [BATCHES]
//
// STATES random states (joints uniform in +/-1.5 rad, random base pose, v, a, tau standard normal)
// are prepared once; each algorithm is then run over all of them BATCHES times (in interleaved
// rounds), and the median over batches of the mean time per call is printed, in microseconds, as
// one JSON object on stdout.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/center-of-mass.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/joint-configuration.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/multibody.hpp"
#include "pinocchio/parsers/urdf.hpp"

using pinocchio::Data;
using pinocchio::Model;
using Vec = Eigen::VectorXd;

namespace {

// Keeps the optimiser from discarding a result.
template <typename T>
inline void keep(const T& x) {
  asm volatile("" : : "g"(&x) : "memory");
}

double median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  const size_t n = x.size();
  return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

// Appends to `per_call` the mean time per call (µs) of f(i) over i in [0, n), for `batches` batches.
void time_us(int n, int batches, const std::function<void(int)>& f, std::vector<double>& per_call) {
  for (int i = 0; i < n; ++i) f(i);  // warm up
  for (int b = 0; b < batches; ++b) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) f(i);
    const auto t1 = std::chrono::steady_clock::now();
    per_call.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / n);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s URDF [STATES] [BATCHES]\n", argv[0]);
    return 2;
  }
  const std::string urdf = argv[1];
  const int n = argc > 2 ? std::stoi(argv[2]) : 100;
  const int batches = argc > 3 ? std::stoi(argv[3]) : 2000;

  Model model;
  pinocchio::urdf::buildModel(urdf, pinocchio::JointModelFreeFlyer(), model);
  Data data(model);
  const std::string frame = model.existFrame("r_sole") ? "r_sole" : model.frames.back().name;
  const auto fid = model.getFrameId(frame);

  std::mt19937_64 rng(42);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uni(-1.5, 1.5);
  std::vector<Vec> qs, vs, as, taus;
  for (int i = 0; i < n; ++i) {
    Vec q = pinocchio::neutral(model);
    for (int k = 0; k < 3; ++k) q[k] = uni(rng);
    Eigen::Vector4d quat(normal(rng), normal(rng), normal(rng), normal(rng));
    q.segment<4>(3) = quat.normalized();
    for (Eigen::Index k = 7; k < model.nq; ++k) q[k] = uni(rng);  // revolute joints only here
    Vec v(model.nv), a(model.nv), tau(model.nv);
    for (Eigen::Index k = 0; k < model.nv; ++k) {
      v[k] = normal(rng);
      a[k] = normal(rng);
      tau[k] = 10.0 * normal(rng);
    }
    qs.push_back(q);
    vs.push_back(v);
    as.push_back(a);
    taus.push_back(tau);
  }
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, model.nv);

  // The algorithms are timed in ROUNDS interleaved rounds of batches / ROUNDS batches each, so that
  // a slow spell of the machine spreads over all of them; the median is over all batches.
  const int ROUNDS = 10;
  struct Row {
    const char* name;
    std::function<void(int)> f;
    std::vector<double> per_call;
  };
  std::vector<Row> rows;
  auto run = [&](const char* name, const std::function<void(int)>& f) { rows.push_back({name, f, {}}); };
  run("rnea", [&](int i) { keep(pinocchio::rnea(model, data, qs[i], vs[i], as[i])); });
  run("nonLinearEffects", [&](int i) { keep(pinocchio::nonLinearEffects(model, data, qs[i], vs[i])); });
  run("computeGeneralizedGravity",
      [&](int i) { keep(pinocchio::computeGeneralizedGravity(model, data, qs[i])); });
  run("crba", [&](int i) { keep(pinocchio::crba(model, data, qs[i])); });
  run("aba", [&](int i) { keep(pinocchio::aba(model, data, qs[i], vs[i], taus[i])); });
  run("computeJointJacobians",
      [&](int i) { keep(pinocchio::computeJointJacobians(model, data, qs[i])); });
  // getFrameJacobian alone, on the joint Jacobians computed above (state of the last call)
  run("getFrameJacobian", [&](int) {
    J.setZero();
    pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
    keep(J);
  });
  run("forwardKinematics_q_v_a",
      [&](int i) { pinocchio::forwardKinematics(model, data, qs[i], vs[i], as[i]); keep(data.oMi); });
  run("jacobianCenterOfMass",
      [&](int i) { keep(pinocchio::jacobianCenterOfMass(model, data, qs[i], true)); });
  run("centerOfMass_q_v_a",
      [&](int i) { keep(pinocchio::centerOfMass(model, data, qs[i], vs[i], as[i])); });

  for (int r = 0; r < ROUNDS; ++r)
    for (auto& row : rows) time_us(n, std::max(1, batches / ROUNDS), row.f, row.per_call);

  std::printf("{\"robot\": \"%s\", \"nq\": %d, \"nv\": %d, \"frame\": \"%s\", \"states\": %d, \"batches\": %d,\n",
              urdf.c_str(), model.nq, model.nv, frame.c_str(), n, batches);
  // integrity check against Python: |g(neutral)| (pinocchio.computeGeneralizedGravity)
  const double g_neutral = pinocchio::computeGeneralizedGravity(model, data, pinocchio::neutral(model)).norm();
  std::printf(" \"check_g_neutral_norm\": %.12g,\n", g_neutral);
  std::printf(" \"statistic\": \"median over batches of the mean time per call\", \"unit\": \"us\",\n");
  std::printf(" \"us_per_call\": {");
  for (size_t k = 0; k < rows.size(); ++k)
    std::printf("%s\n  \"%s\": %.4f", k ? "," : "", rows[k].name, median(rows[k].per_call));
  std::printf("\n }}\n");
  return 0;
}
