#pragma once
// Particle and bond snapshots of a DEM state for ParaView/VisIt (HDF5 + XDMF 2).
//
// NAME.h5 (HDF5 C API; attributes time, box_length, particle_count, bond_count):
//   /particles/position [N][3]           centres, wrapped into [0, L)^3 (L0)
//   /particles/velocity [N][3]           (U0)
//   /particles/angular_velocity [N][3]   (1/T0)
//   /particles/radius [N]                (L0)
//   /particles/agglomerate [N]           agglomerate id (dem/agglomerate.hpp: numbered by the
//                                        smallest member id, so the same bond graph gives the same ids)
//   /particles/agglomerate_size [N]      A of that agglomerate
//   /bonds/points [2B][3]                the two centres of each bond, the second through the
//                                        minimum image (a bond across the periodic boundary is drawn
//                                        short, sticking out of the box, not across it)
//   /bonds/connectivity [B][2]           0 1, 2 3, ... (line cells over bonds/points)
//   /bonds/particles [B][2]              the particle ids i < j of each bond
//   /bonds/age [B]                       t − t_formed (T0)
//   /bonds/normal_load [B]               F_NE/F_C = 4(â³ − â^{3/2}) of the JKR law (dem/jkr.hpp):
//                                        > 0 compressive, < 0 tensile, −1 the pull-off force
//   /bonds/overlap [B]                   δ/r_p of the smaller sphere
// NAME.xdmf: a spatial collection of two grids, "particles" (Polyvertex, every /particles dataset
// as a node attribute) and "bonds" (Polyline of 2 nodes, age, normal_load, overlap as cell
// attributes; left out while there is no bond). Both files are written under a temporary name and renamed when complete.
//
// A time series (series.xdmf) is a temporal collection holding each snapshot's grids (and, when
// given, those of the flow snapshot of flow/field_io.hpp at the same time; copied in, no XInclude),
// so ParaView opens the fluid and the agglomerates together as one animation. The HDF5 files are
// named relative to the XDMF files: keep them in one folder.
#include <filesystem>
#include <string>
#include <vector>

#include "dem/system.hpp"

namespace agglo::dem {

// Writes NAME.h5 and NAME.xdmf (path without extension) for the system's current state.
void write_particle_snapshot(const std::filesystem::path& path_without_extension, const System& system);

struct SnapshotSeriesEntry {
  double time = 0.0;
  std::string particles;  // NAME.xdmf of write_particle_snapshot, in the series file's folder
  std::string flow;       // NAME.xdmf of flow::write_snapshot, in the same folder; "" = none
};
// Writes the temporal collection (atomically) over the entries, in their order.
void write_snapshot_series(const std::filesystem::path& series_file, const std::vector<SnapshotSeriesEntry>& entries);

}  // namespace agglo::dem
