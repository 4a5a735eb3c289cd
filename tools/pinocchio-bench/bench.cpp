// Pinocchio C++ reference benchmark for Saffron.
//
// Measures the median wall-clock time per call (ns) of Pinocchio's core
// rigid-body algorithms on a URDF model, over N random states.
//
// The algorithm headers (pinocchio/algorithm/*.hpp) are included directly and,
// unless PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION is defined at compile time,
// every algorithm template is instantiated in THIS translation unit and
// compiled with OUR flags (g++ -O3 -DNDEBUG, default instruction set).
// With -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION the headers declare
// `extern template` for the double/VectorXd instantiations and the calls go
// to the precompiled code in libpinocchio_default.so instead (build.sh builds
// that variant as build/bench_prebuilt, for comparison only).
//
// Usage: bench URDF [--fixed] [--states N] [--rounds R] [--seed S]
//
// Timing method (see README.md):
//   * warm-up: one full pass over all N states, untimed.
//   * "median_ns": R rounds; each round runs the algorithm once on each of
//     the N states in a loop and is timed as a whole with steady_clock; the
//     per-call time of a round is elapsed/N; the reported number is the median
//     of the R per-round averages.
//   * "per_call_median_ns": one extra pass in which every call is timed
//     individually (steady_clock::now() before and after); median of the N
//     individual times (includes the timer overhead, reported separately).
//   * cholesky: each round runs crba on state i UNTIMED, then times only
//     cholesky::decompose individually; the per-round average is the mean of
//     those N individual times (so it includes the timer overhead).

#include <pinocchio/multibody.hpp> // Model, Data (Pinocchio 4 layout)
#include <pinocchio/parsers/urdf.hpp>

#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/cholesky.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <sys/resource.h>

#ifndef BENCH_COMPILER_STRING
#define BENCH_COMPILER_STRING "unknown"
#endif

using Clock = std::chrono::steady_clock;

namespace
{
  volatile double g_sink = 0.0; // defeats dead-code elimination

  double median(std::vector<double> xs)
  {
    if (xs.empty())
      return 0.0;
    std::sort(xs.begin(), xs.end());
    const size_t n = xs.size();
    return (n % 2) ? xs[n / 2] : 0.5 * (xs[n / 2 - 1] + xs[n / 2]);
  }

  struct Result
  {
    std::string name;
    double median_ns;          // median over rounds of per-round average
    double per_call_median_ns; // median of individually timed calls
    double min_round_ns;       // fastest round average
    double max_round_ns;       // slowest round average
  };

  struct Timing
  {
    int states;
    int rounds;
  };

  // call(i) runs the algorithm on state i and returns some scalar of its output.
  Result benchBatch(const std::string & name, const Timing & t, const std::function<double(int)> & call_fn)
  {
    // std::function adds one indirect call (~1-2 ns) per call; negligible for
    // these algorithms (us range), and identical for all of them.
    double acc = 0.0;
    for (int i = 0; i < t.states; ++i) // warm-up
      acc += call_fn(i);

    std::vector<double> rounds;
    rounds.reserve(t.rounds);
    for (int r = 0; r < t.rounds; ++r)
    {
      const auto t0 = Clock::now();
      for (int i = 0; i < t.states; ++i)
        acc += call_fn(i);
      const auto t1 = Clock::now();
      rounds.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / t.states);
    }

    std::vector<double> single;
    single.reserve(t.states);
    for (int i = 0; i < t.states; ++i)
    {
      const auto t0 = Clock::now();
      acc += call_fn(i);
      const auto t1 = Clock::now();
      single.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    }
    g_sink = g_sink + acc;

    Result res;
    res.name = name;
    res.median_ns = median(rounds);
    res.per_call_median_ns = median(single);
    res.min_round_ns = *std::min_element(rounds.begin(), rounds.end());
    res.max_round_ns = *std::max_element(rounds.begin(), rounds.end());
    return res;
  }

  // prep(i) is run untimed, then call() is timed individually.
  Result benchPrepared(
    const std::string & name,
    const Timing & t,
    const std::function<void(int)> & prep,
    const std::function<double()> & call_fn)
  {
    double acc = 0.0;
    for (int i = 0; i < t.states; ++i) // warm-up
    {
      prep(i);
      acc += call_fn();
    }
    std::vector<double> rounds;
    std::vector<double> single;
    rounds.reserve(t.rounds);
    single.reserve(static_cast<size_t>(t.states) * t.rounds);
    for (int r = 0; r < t.rounds; ++r)
    {
      double sum = 0.0;
      for (int i = 0; i < t.states; ++i)
      {
        prep(i);
        const auto t0 = Clock::now();
        acc += call_fn();
        const auto t1 = Clock::now();
        const double dt = std::chrono::duration<double, std::nano>(t1 - t0).count();
        sum += dt;
        single.push_back(dt);
      }
      rounds.push_back(sum / t.states);
    }
    g_sink = g_sink + acc;

    Result res;
    res.name = name;
    res.median_ns = median(rounds);
    res.per_call_median_ns = median(single);
    res.min_round_ns = *std::min_element(rounds.begin(), rounds.end());
    res.max_round_ns = *std::max_element(rounds.begin(), rounds.end());
    return res;
  }

  double timerOverheadNs()
  {
    std::vector<double> d;
    d.reserve(10000);
    for (int i = 0; i < 10000; ++i)
    {
      const auto t0 = Clock::now();
      const auto t1 = Clock::now();
      d.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    }
    return median(d);
  }

  std::string baseName(const std::string & path)
  {
    const auto pos = path.find_last_of('/');
    return pos == std::string::npos ? path : path.substr(pos + 1);
  }

  std::string jsonEscape(const std::string & s)
  {
    std::string o;
    for (char c : s)
    {
      if (c == '"' || c == '\\')
      {
        o += '\\';
        o += c;
      }
      else if (static_cast<unsigned char>(c) < 0x20)
        o += ' ';
      else
        o += c;
    }
    return o;
  }

  void usage(const char * argv0)
  {
    std::fprintf(
      stderr, "usage: %s URDF [--fixed] [--states N] [--rounds R] [--seed S]\n", argv0);
  }
} // namespace

int main(int argc, char ** argv)
{
  std::string urdf_path;
  bool fixed = false;
  int n_states = 2000;
  int n_rounds = 20;
  unsigned seed = 42;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--fixed")
      fixed = true;
    else if (a == "--states" && i + 1 < argc)
      n_states = std::atoi(argv[++i]);
    else if (a == "--rounds" && i + 1 < argc)
      n_rounds = std::atoi(argv[++i]);
    else if (a == "--seed" && i + 1 < argc)
      seed = static_cast<unsigned>(std::strtoul(argv[++i], nullptr, 10));
    else if (a == "-h" || a == "--help")
    {
      usage(argv[0]);
      return 0;
    }
    else if (!a.empty() && a[0] == '-')
    {
      usage(argv[0]);
      return 2;
    }
    else
      urdf_path = a;
  }
  if (urdf_path.empty() || n_states <= 0 || n_rounds <= 0)
  {
    usage(argv[0]);
    return 2;
  }

  using namespace pinocchio;
  Model model;
  try
  {
    if (fixed)
      pinocchio::urdf::buildModel(urdf_path, model);
    else
      pinocchio::urdf::buildModel(urdf_path, JointModelFreeFlyer(), model);
  }
  catch (const std::exception & e)
  {
    std::fprintf(stderr, "failed to load %s: %s\n", urdf_path.c_str(), e.what());
    return 1;
  }
  Data data(model);

  // Finite bounds for randomConfiguration: free-flyer translation in [-1, 1].
  // The URDF parser leaves all 7 free-flyer bounds infinite; the quaternion
  // part is sampled uniformly on SO(3) whatever its bounds, which are set to
  // [-1, 1] only to make them finite (as Pinocchio's sample models do).
  if (!fixed)
  {
    model.lowerPositionLimit.head<7>().setConstant(-1.0);
    model.upperPositionLimit.head<7>().setConstant(1.0);
  }
  for (Eigen::Index k = 0; k < model.nq; ++k)
  {
    if (!std::isfinite(model.lowerPositionLimit[k]) || !std::isfinite(model.upperPositionLimit[k]))
    {
      // Continuous joints (unbounded) would make randomConfiguration throw.
      std::fprintf(stderr, "note: q[%ld] has infinite bounds, clamping to [-pi, pi]\n", (long)k);
      model.lowerPositionLimit[k] = -M_PI;
      model.upperPositionLimit[k] = M_PI;
    }
  }

  // Random states. randomConfiguration uses std::rand internally.
  std::srand(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  std::vector<Eigen::VectorXd> qs(n_states), vs(n_states), as(n_states), taus(n_states);
  for (int i = 0; i < n_states; ++i)
  {
    qs[i] = randomConfiguration(model);
    vs[i].resize(model.nv);
    as[i].resize(model.nv);
    taus[i].resize(model.nv);
    for (int k = 0; k < model.nv; ++k)
      vs[i][k] = U(rng);
    for (int k = 0; k < model.nv; ++k)
      as[i][k] = U(rng);
    for (int k = 0; k < model.nv; ++k)
      taus[i][k] = U(rng);
  }

  const Timing T{n_states, n_rounds};
  struct rusage ru0;
  getrusage(RUSAGE_SELF, &ru0);
  const auto wall0 = Clock::now();
  const double timer_ns = timerOverheadNs();
  std::vector<Result> results;

  results.push_back(benchBatch("fk", T, [&](int i) {
    forwardKinematics(model, data, qs[i], vs[i], as[i]);
    return data.oMi.back().translation()[0] + data.a.back().linear()[0];
  }));
  results.push_back(benchBatch("crba", T, [&](int i) {
    crba(model, data, qs[i]); // default convention (LOCAL in Pinocchio 4.1)
    return data.M(0, model.nv - 1);
  }));
  results.push_back(benchBatch("crba_world", T, [&](int i) {
    crba(model, data, qs[i], Convention::WORLD);
    return data.M(0, model.nv - 1);
  }));
  results.push_back(benchBatch("rnea", T, [&](int i) {
    rnea(model, data, qs[i], vs[i], as[i]);
    return data.tau[model.nv - 1];
  }));
  results.push_back(benchBatch("nle", T, [&](int i) {
    nonLinearEffects(model, data, qs[i], vs[i]);
    return data.nle[model.nv - 1];
  }));
  results.push_back(benchBatch("aba", T, [&](int i) {
    aba(model, data, qs[i], vs[i], taus[i]); // default convention (LOCAL in 4.1)
    return data.ddq[model.nv - 1];
  }));
  results.push_back(benchBatch("aba_world", T, [&](int i) {
    aba(model, data, qs[i], vs[i], taus[i], Convention::WORLD);
    return data.ddq[model.nv - 1];
  }));
  results.push_back(benchBatch("jacobians", T, [&](int i) {
    computeJointJacobians(model, data, qs[i]);
    return data.J(0, model.nv - 1);
  }));
  results.push_back(benchBatch("com_jacobian", T, [&](int i) {
    jacobianCenterOfMass(model, data, qs[i]);
    return data.Jcom(0, model.nv - 1);
  }));
  results.push_back(benchBatch("centroidal", T, [&](int i) {
    ccrba(model, data, qs[i], vs[i]);
    return data.Ag(0, model.nv - 1);
  }));
  results.push_back(benchBatch("all_terms", T, [&](int i) {
    computeAllTerms(model, data, qs[i], vs[i]);
    return data.M(0, model.nv - 1) + data.nle[0];
  }));
  results.push_back(benchPrepared(
    "cholesky", T, [&](int i) { crba(model, data, qs[i]); },
    [&]() {
      cholesky::decompose(model, data);
      return data.Dinv[0];
    }));

  const double wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  struct rusage ru1;
  getrusage(RUSAGE_SELF, &ru1);
  // Involuntary context switches during the timed part: a non-trivial count
  // means another process competed for the CPU and the numbers are suspect.
  const long nivcsw = ru1.ru_nivcsw - ru0.ru_nivcsw;
  const double cpu_s = (ru1.ru_utime.tv_sec - ru0.ru_utime.tv_sec)
                       + 1e-6 * (ru1.ru_utime.tv_usec - ru0.ru_utime.tv_usec)
                       + (ru1.ru_stime.tv_sec - ru0.ru_stime.tv_sec)
                       + 1e-6 * (ru1.ru_stime.tv_usec - ru0.ru_stime.tv_usec);

#ifdef PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
  const char * inst = "prebuilt (extern template -> libpinocchio_default.so)";
#else
  const char * inst = "header (instantiated in bench.cpp with the flags below)";
#endif

  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(1);
  os << "{\"robot\": \"" << jsonEscape(baseName(urdf_path)) << "\"";
  os << ", \"root\": \"" << (fixed ? "fixed" : "free-flyer") << "\"";
  os << ", \"nq\": " << model.nq << ", \"nv\": " << model.nv << ", \"njoints\": " << model.njoints;
  os << ", \"pinocchio_version\": \"" << PINOCCHIO_VERSION << "\"";
  os << ", \"eigen_version\": \"" << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "."
     << EIGEN_MINOR_VERSION << "\"";
  os << ", \"compiler\": \"" << jsonEscape(BENCH_COMPILER_STRING) << "\"";
  os << ", \"instantiation\": \"" << inst << "\"";
  os << ", \"states\": " << n_states << ", \"rounds\": " << n_rounds;
  os << ", \"timer_overhead_ns\": " << timer_ns;
  os << ", \"bench_wall_s\": " << wall_s << ", \"bench_cpu_s\": " << cpu_s
     << ", \"involuntary_ctx_switches\": " << nivcsw;
  os << ", \"median_ns\": {";
  for (size_t k = 0; k < results.size(); ++k)
    os << (k ? ", " : "") << "\"" << results[k].name << "\": " << results[k].median_ns;
  os << "}, \"per_call_median_ns\": {";
  for (size_t k = 0; k < results.size(); ++k)
    os << (k ? ", " : "") << "\"" << results[k].name << "\": " << results[k].per_call_median_ns;
  os << "}, \"round_min_max_ns\": {";
  for (size_t k = 0; k < results.size(); ++k)
    os << (k ? ", " : "") << "\"" << results[k].name << "\": [" << results[k].min_round_ns << ", "
       << results[k].max_round_ns << "]";
  os << "}}";
  std::cout << os.str() << std::endl;
  return 0;
}
