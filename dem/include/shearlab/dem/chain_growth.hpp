// Chain sample generator: grows chains of touching-or-gapped beads as random
// walks in an axis-aligned box, for the direct shear scene (issue 5).
//
// Each new bead sits at a centre distance drawn uniformly in
// [2r, 2r + gap_max] from the previous one (the paper's I-links let beads
// separate by up to gap_max), in a direction drawn uniformly on the spherical
// cap of half-angle theta_max around the previous bond vector (so the bend
// angle between consecutive bonds is <= theta_max). A candidate that overlaps
// a placed bead or pokes out of the box is rejected; after
// max_tries_per_bead rejections the chain is removed and regrown from a new
// start, up to max_restarts_per_chain times. Overlaps are checked on a cell
// grid, so the cost per candidate is constant; the candidates of the whole
// sample are bounded (max_candidates_per_bead), so is the time.
//
// Deterministic for a seed on every platform with IEEE doubles: the generator
// is std::mt19937_64 and the uniform transform is our own (the std
// distributions differ between standard library versions).
#pragma once

#include <cstdint>
#include <vector>

#include "shearlab/core/fields.hpp"
#include "shearlab/dem/scene.hpp"

namespace shearlab::dem {

struct ChainGrowthOptions {
  /// Number of chains to grow, [1, 1e9].
  int n_chains = 100;
  /// Beads per chain N, [1, 100000] (1 = unlinked beads).
  int beads_per_chain = 12;
  /// Bead radius r, m, (0, 1] (the paper's beads: 2 mm diameter).
  double radius_m = 1.0e-3;
  /// Largest extra separation of linked beads beyond touching, m, in [0, 2r]
  /// (the paper's I-links: 1 mm). Link centre distances lie in
  /// [2r, 2r + gap_max].
  double gap_max_m = 1.0e-3;
  /// Largest bend angle between consecutive bond vectors, degrees, in
  /// [0, 180] (match dem.links.theta_max_deg).
  double theta_max_deg = 40.0;
  /// Box corners, m; every edge must be >= 2r. Bead centres stay at least r
  /// from every face.
  Vec3 box_min_m{0.0, 0.0, 0.0};
  Vec3 box_max_m{0.06, 0.06, 0.04};
  /// Seed of the random walk (std::mt19937_64).
  std::uint64_t seed = 1;
  /// Rejected candidates per bead before the chain is restarted, [1, 1e6].
  int max_tries_per_bead = 100;
  /// Restarts per chain before the generator gives up (ConfigError), [0, 1e6].
  int max_restarts_per_chain = 50;
  /// Candidate positions tried for the whole sample, per bead of it, before
  /// the generator gives up (ConfigError naming the keys to change), [1, 1e9]:
  /// bounds the time of a sample that cannot grow (chains far longer than
  /// the box). The samples of the tests and the sweep need at most about
  /// 30 per bead.
  double max_candidates_per_bead = 1000.0;
  /// Memory the caller needs per bead once grown, bytes (the DEM engine's
  /// by default), [0, 1e9]: a sample whose growth and simulation would not
  /// fit the machine's memory is refused before anything is allocated.
  double simulation_bytes_per_bead = kEngineBytesPerBead;

  /// Ranges and consistency; throws one ConfigError naming every violation
  /// ("chain_growth.<key>"), its value and the constraint.
  void validate() const;
};

/// The keys of ChainGrowthOptions (core/fields.hpp).
const core::Fields<ChainGrowthOptions>& chain_growth_fields();
core::Json to_json(const ChainGrowthOptions& options);
/// Defaults + the keys present in j (unknown keys and wrong types are one
/// ConfigError); path names the object in messages. Does not validate.
ChainGrowthOptions chain_growth_from_json(const core::Json& j, const std::string& path = "chain_growth");
/// Beads in the order dem::Scene's chains.chain_length expects: chain c
/// occupies indices [c N, (c + 1) N), from one end to the other.
struct ChainSample {
  std::vector<double> x, y, z;      // centres, m
  std::vector<int> chain_id;        // 0 .. n_chains - 1
  std::vector<int> index_in_chain;  // 0 .. N - 1
  int beads_per_chain = 1;
  double radius_m = 0.0;
  /// Bead volume over box volume.
  double packing_fraction = 0.0;
  /// Chains regrown from scratch after a dead end (diagnostic).
  std::int64_t restarts = 0;

  std::size_t size() const { return x.size(); }
  /// Centres as Vec3, for dem::Scene::particles.positions_m.
  std::vector<Vec3> positions() const;
};

/// Grows the sample; validates options first. Throws ConfigError
/// "could place only K of M chains ..." when the box is too full, and
/// "gave up after N candidate positions ..." when the candidate budget
/// (max_candidates_per_bead) is spent.
ChainSample grow_chains(const ChainGrowthOptions& options);

}  // namespace shearlab::dem
