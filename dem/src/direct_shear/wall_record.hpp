// Recording the wall view during shearing: the beads behind the transparent
// wall, a frame at a time, cheap enough to take every 0.001 of shear strain
// (no contact lists). Layout in docs/hdf5_schema.md, "/wall" (internal).
#pragma once

#include <cstdint>

#include "rig.hpp"
#include "shearlab/core/hdf5.hpp"

namespace shearlab::dem::ds {

/// Appends frame k: the beads whose centre lies within
/// output.wall_depth_diameters of the transparent wall.
void record_wall_frame(core::H5File& f, const DirectShearOptions& o, const ShearRig& P, const Engine& e,
                       const Protocol& p, std::int64_t k);

/// The end of a run: the appended rows become /wall (frames table, per-bead
/// arrays, attributes). Nothing when the wall view was off.
void finish_wall_view(core::H5File& f, const DirectShearOptions& o, const ShearRig& P);

}  // namespace shearlab::dem::ds
