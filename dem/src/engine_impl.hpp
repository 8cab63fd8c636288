// Engine::Impl: the engine's parts, each owning its state (bead_state.hpp,
// neighbor_list.hpp, wall_set.hpp, chain_links.hpp, the laws of
// laws/registry.hpp), and the passes of a step over them. Internal to dem/:
// engine.cpp (set-up, the step), records.cpp (contacts, links, energies,
// snapshots, checkpoints).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "bead_state.hpp"
#include "chain_links.hpp"
#include "domain.hpp"
#include "laws/registry.hpp"
#include "neighbor_list.hpp"
#include "pair_batch.hpp"
#include "shearlab/dem/engine.hpp"
#include "wall_set.hpp"
#include "work_split.hpp"

namespace shearlab::dem {

struct Engine::Impl {
  using Hist = laws::ContactHistory;

  Scene sc;
  EngineInfo info;
  int T = 1;
  std::int64_t N = 0;
  double dt = 0;

  BeadState b;
  Domain dom;
  NeighborList nl;
  WallSet ws;
  ChainLinks cl;
  WorkSplit split;          ///< each thread's beads, links and bends (balanced at each rebuild)
  laws::LawPair laws;       ///< the scene's contact model: bead-bead and bead-wall law
  laws::LinearSpring push;  ///< the touching links' push (the bead-bead normal spring)

  /// Calls f(pair law, wall law) with the scene's contact model: the kernel
  /// is compiled once per law of the registry.
  template <class F>
  decltype(auto) with_laws(F&& f) const {
    return std::visit([&](const auto& p) -> decltype(auto) { return f(p.first, p.second); }, laws);
  }

  // Per-thread force sums (a row per bead) and per-thread group force sums.
  std::vector<ForceRows> tbuf;
  std::vector<std::vector<double>> gbuf;
  std::vector<std::vector<std::int32_t>> link_buf;  ///< per thread: the links (bends) that act
  std::vector<PairBatch> pbatch;                    ///< per thread: the touching pairs the law runs on

  std::int64_t step = 0;
  double time = 0;
  std::int64_t rebuilds = 0;
  StageTimes times;

  void init();
  void load_beads();
  void setup_domain();
  void compute_dt();
  void check_initial_overlaps();
  void rebuild(bool sort);
  void balance() { split.balance(T, N, nl, ws, cl); }
  /// One force evaluation (dth > 0: with the second half kick). With
  /// drift_next, each thread then also gives its beads the next step's first
  /// half kick and drift in the same parallel region (no second fork/join,
  /// the lines still in cache); returns the largest squared displacement
  /// since the last rebuild, as kick_drift() does (0 without drift_next).
  double forces(double dth, bool drift_next);
  template <class Law>
  double forces_with(const Law& lp, const Law& lw, double dth, bool drift_next);
  template <class Law, bool kRoll, bool kPer, bool kLocal>
  double forces_t(const Law& lp, const Law& lw, double dth, bool drift_next);
  // The passes of one force evaluation, each called by every thread inside
  // the step's parallel region on its share (split); F: this thread's buffer.
  template <class Law, bool kRoll, bool kPer>
  void pair_pass(const Law& lp, double dth, double* F);
  template <class Law>
  void wall_pass(const Law& lw, double dth, double* F, double* group_force);
  template <bool kLocal>
  void gather_kick(bool kick);
  /// n steps; between (may be empty) runs after each step but the last,
  /// with the beads already drifted for the next step (see Engine::step).
  void run_steps(std::int64_t n, const std::function<void()>& between);
  /// A step's part after the drift: clock, walls, the rebuild if a bead
  /// (maxd2: largest squared displacement) or a wall moved half a skin.
  void after_drift(double maxd2, double t0);
  template <bool kPer>
  double kick_drift();
  /// The first half kick and drift of beads [i0, i1); their largest squared
  /// displacement since the last rebuild.
  template <bool kPer>
  double drift_range(std::int64_t i0, std::int64_t i1);
  /// Set while Engine::step's between-steps callback runs: the bead
  /// accessors refuse then (the beads are half a step ahead).
  bool in_between = false;
  void require_step_boundary(const char* what) const;
  double wall_distance_of(std::int64_t i, std::int32_t w, double* n) const {
    return ws.distance(ws.walls[w], b, i, n);
  }
};

}  // namespace shearlab::dem
