// The numbers of docs/analysis.md: margins, poles and disturbance gains of every controller at
// hover (paper 4.1 reference), and the sine identification through the nonlinear simulation.
//   build/bench/analysis_report
#include <complex>

#include "analysis.hpp"
#include "sim.hpp"
#include "tuning.hpp"
using cd = std::complex<double>;
#include <cmath>
#include <cstdio>
using namespace quadlab;
static void Margins() {
  Params p;
  p.smc.boundary = 0.1;
  OperatingPointSpec spec;
  spec.reference = {4, 3, 6, 0.785398};
  const char* ax[] = {"x", "y", "z", "roll", "pitch", "yaw"};
  for (ControllerKind k : kAllControllers) {
    auto r = Analyze(p, k, 0.001, spec, {});
    printf("== %s: n=%d stable=%d radius=%.6f local=%d newton=%d residual=%.2g\n",
           std::string(ControllerId(k)).c_str(), r.model.n, r.stable, r.spectral_radius,
           r.local_approximation, r.op.newton_iterations, r.op.residual);
    double slow = 1e9;
    const PoleInfo* sp = nullptr;
    double minz = 1e9;
    const PoleInfo* zp = nullptr;
    for (auto& pi : r.poles) {
      if (!pi.has_s) continue;
      if (-pi.s.real() < slow) {
        slow = -pi.s.real();
        sp = &pi;
      }
      if (pi.zeta < minz) {
        minz = pi.zeta;
        zp = &pi;
      }
    }
    printf("  slowest pole s=%.4f%+.4fi (%s); least damped s=%.3f%+.3fi wn=%.3f zeta=%.3f (%s)\n",
           sp->s.real(), sp->s.imag(), sp->dominant_states[0].c_str(), zp->s.real(), zp->s.imag(),
           zp->wn, zp->zeta, zp->dominant_states[0].c_str());
    for (auto& l : r.loops)
      printf(
          "  %-5s GM %6.2f dB @ %7.3f  GMlow %7.2f dB @ %6.3f  PM %6.2f deg @ %7.3f rad/s  Ms "
          "%.3f\n",
          ax[l.axis], l.gain_margin_db, l.phase_crossover, l.gain_margin_low_db,
          l.phase_crossover_low, l.phase_margin_deg, l.crossover, l.ms);
    for (auto& [a, f] : r.disturbance) {
      if (a < 3) continue;
      double pk = -1e9, wpk = 0;
      size_t i1 = 0;
      for (size_t i = 0; i < f.w.size(); ++i) {
        if (f.mag_db[i] > pk) {
          pk = f.mag_db[i];
          wpk = f.w[i];
        }
        if (std::fabs(f.w[i] - 2 * M_PI) < std::fabs(f.w[i1] - 2 * M_PI)) i1 = i;
      }
      auto one = Response(r.model, a, a, {2 * M_PI});
      printf(
          "  T_d->%s: peak %.2f dB at %.3f rad/s; at 1 Hz %.2f dB (%.4f rad per rad/s^2), %.1f "
          "deg\n",
          ax[a], pk, wpk, one.mag_db[0], std::pow(10, one.mag_db[0] / 20), one.phase_deg[0]);
    }
  }
  // default pid-adrc gains as bandwidths
  auto bw = CurrentBandwidths(ControllerKind::kPidAdrc, 0, Params{});
  printf(
      "pid-adrc defaults as bandwidths: wo(beta1)=%.3f wc(k2)=%.3f; beta2->wo=%.3f beta3->wo=%.3f "
      "k1->wc=%.3f\n",
      bw.wo, bw.wc, std::sqrt(300 / (3 * std::pow(0.01, 0.5))),
      std::cbrt(1000 / std::pow(0.01, 0.75)), std::sqrt(6 / std::pow(0.01, 0.25)));
}

static void Sine() {
  for (ControllerKind k :
       {ControllerKind::kPidAdrc, ControllerKind::kLadrc, ControllerKind::kPid}) {
    Params p;
    AnalysisOptions opt;
    opt.axes = {3};
    const AnalysisResult ar = Analyze(p, k, 0.001, {{0, 0, 3, 0}, {}, {}}, opt);
    double wdb = 0, wdeg = 0;
    for (double f : {0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0}) {
      SimConfig cfg;
      cfg.scenario = "gusty-hover";
      cfg.controllers = {k};
      Simulation sim(cfg, p);
      sim.disturbances().Clear();
      DisturbanceSpec d;
      d.kind = DisturbanceKind::kSine;
      d.channel = Channel::kRoll;
      d.magnitude = 0.01;
      d.frequency = f;
      sim.disturbances().Add(d);
      const double settle = std::max(30.0, 3 / f), periods = std::max(4.0, std::ceil(2 * f));
      auto res = RunBatch(sim, settle + periods / f);
      cd acc = 0;
      int n = 0;
      const double w = 2 * M_PI * f;
      for (auto& s : res[0].samples)
        if (s.t >= settle - 1e-9 && s.t < res[0].samples.back().t - 1e-9) {
          acc += s.s.roll * std::exp(cd(0, -w * s.t));
          ++n;
        }
      cd g = cd(0, 2.0) * acc / (double)n / 0.01;
      auto fr = Response(ar.model, 3, 3, {w});
      double db = 20 * std::log10(std::abs(g)) - fr.mag_db[0];
      double deg = std::remainder(std::arg(g) * 180 / M_PI - fr.phase_deg[0], 360.0);
      printf("%s f=%5.2f Hz model %7.2f dB %7.1f deg  sim-model %+.4f dB %+.3f deg\n",
             std::string(ControllerId(k)).c_str(), f, fr.mag_db[0], fr.phase_deg[0], db, deg);
      wdb = std::max(wdb, std::fabs(db));
      wdeg = std::max(wdeg, std::fabs(deg));
    }
    printf("%s worst %.4f dB %.3f deg\n", std::string(ControllerId(k)).c_str(), wdb, wdeg);
  }
}

int main() {
  Margins();
  Sine();
}
