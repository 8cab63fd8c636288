// Micromechanics of a direct shear run (`shearlab dem analyze`, docs/dem.md,
// "Micromechanics"): link tension and its distribution along the
// deformation region, the non-covalent coordination Z_nc and the adjacent
// link force, cumulative rotations, Love-Weber stresses split into
// frictional, link, bending and wall parts in REVs along the region, the
// chains' persistence length, the region's packing fraction and the force
// network for ParaView and as pictures.
//
// Everything works on a State (one snapshot, arrays by bead id) and a
// Region, so tests build networks by hand and read the answer in closed
// form; analyze_run() reads them from a run file.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "shearlab/dem/engine.hpp"
#include "shearlab/dem/sweep.hpp"

namespace shearlab::dem {

/// 3 x 3 tensor, row-major (ij at 3 i + j).
using Tensor3 = std::array<double, 9>;

/// One state of a run for analysis, arrays indexed by bead id.
struct State {
  std::string name;  ///< the snapshot's group name, or what made it
  std::int64_t step = 0;
  double time_s = 0;
  double shear_strain = std::numeric_limits<double>::quiet_NaN();
  double shear_displacement_m = 0;
  std::vector<Vec3> position_m, rotation_rad;  ///< rotation: cumulative vector, integral of omega dt
  std::vector<double> radius_m;
  std::vector<std::int32_t> chain_id, chain_index;  ///< -1 for free beads
  /// A bead-bead frictional contact or a bead-wall contact: force on a
  /// (normal + tangential; b takes the reaction); branch = centre of a -
  /// centre of b for pairs, contact point - centre of a for walls.
  struct Contact {
    std::int64_t a = 0, b = 0;  ///< b: bead id, or wall index for walls
    Vec3 force_N{0, 0, 0};
    Vec3 branch_m{0, 0, 0};
  };
  std::vector<Contact> frictional, walls;
  /// A chain link: scalar force > 0 compressive, < 0 tensile, acting along
  /// branch = centre of a - centre of b (force on a = force_N * branch / |branch|).
  struct Link {
    std::int64_t a = 0, b = 0;
    double force_N = 0;
    Vec3 branch_m{0, 0, 0};
  };
  std::vector<Link> links;
  std::vector<BendRecord> bends;  ///< acting bends and their three-body forces

  std::size_t size() const { return position_m.size(); }
  /// Files one interaction as a snapshot records it (ContactRecord's
  /// convention): a frictional or wall contact as it is, a link as its
  /// scalar force along the branch.
  void add_interaction(ContactKind kind, std::int64_t a, std::int64_t b, const Vec3& force_N,
                       const Vec3& branch_m);
};

/// The engine's current state as a State (forces as a snapshot records them).
State capture_state(const Engine& engine, const std::string& name = "engine");

/// The deformation region: a box x in [x_min, x_max], y in [y_min, y_max],
/// z in [z_min, z_max] (m). L/L0 runs along x from the initiation end (0)
/// to the other end (1): initiation_at_x_min says which end that is.
struct Region {
  double x_min_m = 0, x_max_m = 0, y_min_m = 0, y_max_m = 0, z_min_m = 0, z_max_m = 0;
  bool initiation_at_x_min = true;
  double length_m() const { return x_max_m - x_min_m; }
  double volume_m3() const { return (x_max_m - x_min_m) * (y_max_m - y_min_m) * (z_max_m - z_min_m); }
  /// L/L0 of a position along x (not clamped).
  double along(double x) const {
    const double t = (x - x_min_m) / (x_max_m - x_min_m);
    return initiation_at_x_min ? t : 1.0 - t;
  }
  bool contains(const Vec3& p) const {
    return p[0] >= x_min_m && p[0] <= x_max_m && p[1] >= y_min_m && p[1] <= y_max_m && p[2] >= z_min_m &&
           p[2] <= z_max_m;
  }
};

/// The deformation region of a direct shear snapshot from its bounds
/// {x_min, x_max, z_min, z_max} (m, engine frame), the box width and the
/// shear displacement delta. The lower half moves along +x for delta >= 0,
/// so its trailing wall is at x_min and the fixed half's far wall at x_max;
/// initiation "fixed" puts L/L0 = 0 at the latter, "moving" at the former
/// (AnalyzeOptions::initiation). The snapshots' region_along uses "fixed".
Region deformation_region(const std::array<double, 4>& bounds_m, double width_m, double delta_m,
                          const std::string& initiation = "fixed");

/// The parts of the stress: frictional contacts, chain links, bends (the
/// bending stop's three-body forces) and the box walls.
enum class StressPart : int { Frictional = 0, Link = 1, Bending = 2, Wall = 3 };
constexpr int kStressParts = 4;
const char* stress_part_name(StressPart p);

/// Love-Weber moment of every bead, per part (N m), compression positive:
/// W_p = sum over its interactions of f (x) r. A pair gives f (x) (x_a -
/// x_b) (force on a), half to each bead; a bend f_a (x) (x_a - x_b) + f_c
/// (x) (x_c - x_b), a third to each of its beads; a wall contact f (x) (x_a
/// - x_contact), all to its bead. The stress of a volume V is the sum over
/// the beads whose centres lie in it, over V (the per-atom virial
/// partition, as LAMMPS' compute stress/atom).
struct BeadMoments {
  std::vector<std::array<Tensor3, kStressParts>> w;  ///< [bead][part]
};
BeadMoments bead_moments(const State& s);

/// Stress of one REV: a slab of the region, [x_lo, x_hi] along x, its full
/// width and thickness.
struct RevStress {
  double along = 0;  ///< L/L0 of its centre
  double x_lo_m = 0, x_hi_m = 0;
  std::size_t beads = 0;                     ///< centres inside
  std::array<Tensor3, kStressParts> part{};  ///< Pa, compression positive
  Tensor3 total{};
};
/// REVs of length rev_length_m along the region, centres every stride_m
/// from one REV length / 2 inside each end (the last at most that far from
/// the far end).
std::vector<RevStress> rev_stresses(const State& s, const BeadMoments& w, const Region& r,
                                    double rev_length_m, double stride_m);
/// The whole region as one REV.
RevStress region_stress(const State& s, const BeadMoments& w, const Region& r);

/// Link forces of a set of links (paper's sign: > 0 compressive).
struct LinkStatistics {
  std::size_t links = 0, tensile = 0, compressive = 0;
  double mean_N = std::numeric_limits<double>::quiet_NaN();              ///< signed mean
  double mean_tensile_N = std::numeric_limits<double>::quiet_NaN();      ///< mean |F| of tensile links
  double mean_compressive_N = std::numeric_limits<double>::quiet_NaN();  ///< mean F of compressive links
  double tensile_fraction = std::numeric_limits<double>::quiet_NaN();
  double max_tension_N = 0;  ///< largest |F| in tension
};
/// Over the links whose midpoint lies in the region (region = nullptr: all).
LinkStatistics link_statistics(const State& s, const Region* region = nullptr);

/// Distribution of the link forces in the region: `bins` equal bins over
/// [-m, m], m the largest |F| (count and probability density, 1/N).
struct Histogram {
  std::vector<double> lo, hi, pdf;
  std::vector<std::size_t> count;
};
Histogram link_force_histogram(const State& s, const Region* region, int bins);

/// Binned profiles along L/L0 (bins equal bins over [0, 1]).
struct AlongProfile {
  std::vector<double> along_lo, along_hi;
  std::vector<std::size_t> links, beads;
  std::vector<double> link_mean_N, link_mean_tensile_N, tensile_fraction;
  std::vector<double> rotation_rad;    ///< mean |rotation since the reference|
  std::vector<double> rotation_y_rad;  ///< mean rotation about +y since the reference (the shear's axis)
  std::vector<double> z_nc;            ///< mean non-covalent coordination of the beads
};
/// reference: the state rotations are measured from (gamma = 0 of the
/// shear); nullptr: from the start of the run.
AlongProfile along_profile(const State& s, const Region& r, int bins, const State* reference);

/// |rotation since the reference| of every bead, rad (reference = nullptr:
/// since the start of the run).
std::vector<double> rotation_since(const State& s, const State* reference);

/// Rotation symmetry along the region: centroid = sum along |theta| / sum
/// |theta| (0.5 for symmetric), asymmetry = (R1 - R2) / (R1 + R2) with R1,
/// R2 the summed |theta| of the first and the second half (0 symmetric,
/// > 0 concentrated at the initiation).
struct RotationSymmetry {
  double centroid = std::numeric_limits<double>::quiet_NaN();
  double asymmetry = std::numeric_limits<double>::quiet_NaN();
  double mean_rad = std::numeric_limits<double>::quiet_NaN();
};
RotationSymmetry rotation_symmetry(const State& s, const Region& r, const State* reference);

/// Non-covalent (frictional) contacts of every bead, walls excluded.
std::vector<int> non_covalent_coordination(const State& s);
/// Adjacent link force of every bead: the sum of its links' forces (0 for
/// free beads; paper's sign).
std::vector<double> adjacent_link_force(const State& s);
/// Mean adjacent link force per Z_nc over the chain beads (in the region
/// when region != nullptr): rows z = 0..max.
struct ZncRelation {
  std::vector<int> z_nc;
  std::vector<std::size_t> beads;
  std::vector<double> mean_N, std_N;
};
ZncRelation znc_relation(const State& s, const Region* region = nullptr);

/// Bond-vector correlation C(s) = <t_i . t_{i+s}> over all chains (s = 0 ..
/// N - 2) and the persistence length from ln C(s) = -s l_b / l_p fitted
/// through the origin over the s with C(s) > 0.1 (l_b the mean bond
/// length). NaN without chains of three beads or more.
struct Persistence {
  std::vector<double> correlation;
  double bond_length_m = std::numeric_limits<double>::quiet_NaN();
  double length_m = std::numeric_limits<double>::quiet_NaN();
};
Persistence persistence(const State& s);

/// Solid fraction of the region: each sphere whose centre lies in x and y
/// counts with its exact volume between z_min and z_max (spherical caps).
double packing_fraction(const State& s, const Region& r);

/// Horizontal displacement of the beads between two states over the
/// height (the bulk view of the paper's Fig. 4): beads in the middle third
/// of the region's length (all y), binned in z; v = mean x displacement /
/// the lower half's displacement between the states (1 moving with the
/// lower half, 0 with the upper). gradient = -dv/dz by central differences
/// (one-sided at the ends), the shear zone's width at level p the extent of
/// the contiguous run of bins with gradient >= p max that holds the maximum,
/// its ends interpolated linearly (strain's definition, on one column).
struct VelocityProfile {
  std::vector<double> z_m, v, gradient_1_m;
  std::vector<std::size_t> beads;
  double max_gradient_1_m = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> levels, width_m;
};
VelocityProfile velocity_profile(const State& from, const State& to, const Region& region, double bin_m,
                                 const std::vector<double>& levels);

/// Options of `shearlab dem analyze` (docs/dem.md, "Micromechanics").
struct AnalyzeOptions {
  double rev_length_diameters =
      6.0;  ///< REV length along the region, bead diameters (default: as thick as the region)
  double rev_stride_diameters = 1.0;  ///< REV centres every this many diameters
  std::vector<double> rev_convergence_diameters = {1, 2, 3, 4, 6, 8, 12};
  int bins = 10;                        ///< L/L0 bins of the profiles
  double velocity_bin_diameters = 0.5;  ///< z bins of the velocity profile, bead diameters
  std::vector<double> zone_levels = {0.3, 0.5, 0.7,
                                     0.9};  ///< shear-zone width levels (fractions of the max gradient)
  /// Which end is L/L0 = 0: "fixed" (default), the fixed upper half's far
  /// wall, where the full-size N = 12 run jams (Z_nc highest) and its links
  /// pull hardest, as the paper describes the initiation; "moving", the
  /// moving lower half's trailing wall.
  std::string initiation = "fixed";
  double network_radius_m_per_N = 6.3e-5;  ///< cylinder radius per newton of force (the paper's Fig. 6 scale)
  double network_slab_diameters =
      4.0;  ///< network figure: lines within this y slab about the box's mid-plane (0: all)
  bool png = false;
  bool force = false;
  bool quiet = false;
  void validate() const;
};

struct AnalyzeOutputs {
  std::string h5, xmf, summary_csv;
  std::vector<std::string> csvs, pngs;
  std::size_t states = 0;
  double seconds_per_state = 0;
};

/// Reads run_h5 (a finished direct shear run with contact lists), analyses
/// every shear snapshot and writes DIR/analysis.h5 (+ .xmf), CSVs and, with
/// png, figures. Throws InputError (no snapshots, no contacts, not a direct
/// shear run) or OutputError (outputs exist without force).
AnalyzeOutputs analyze_run(const std::string& run_h5, const std::string& out_dir, const AnalyzeOptions& o);

struct SweepAnalysisOutputs {
  std::string csv;                ///< DIR/micromechanics.csv: one row per case
  std::vector<std::string> pngs;  ///< micromechanics.png, rev_split.png, znc_by_N.png (with chains)
  std::size_t cases = 0, analyzed = 0;
};

/// analyze_run() on every finished case (its <stem>.h5) into
/// DIR/analysis/<stem>/ (skipped when its summary.csv exists, unless
/// o.force), then micromechanics.csv and the figures across the cases: the
/// mean link force normalised by the N = 12 terminal mean at the same
/// sigma, the tension near L/L0 = 0 (0-0.2) over that near 1 (0.8-1), the
/// Z_nc slope, the rotation asymmetry, the shear-zone widths, the REV split
/// at the region's ends (docs/dem.md). Throws InputError without finished
/// cases.
SweepAnalysisOutputs analyze_sweep(const std::vector<SweepCase>& cases, const std::string& dir,
                                   const AnalyzeOptions& o);

}  // namespace shearlab::dem
