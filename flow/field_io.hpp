#pragma once
// HDF5 files of the DNS (HDF5 C API).
//
// Flow-state file (checkpoint, and the field file `agglo dnsdem --initial` starts from):
//   /flow                          group; attributes: format = "agglo-flow-state", version = 1,
//                                  n, dealiasing, viscosity, dt, step, step_origin, time_origin,
//                                  time (informational), has_history, forcing_scheme,
//                                  forcing_band_wavenumber, forcing_power, forcing_target_energy,
//                                  forcing_relaxation_time, forcing_work, body_force_work,
//                                  previous_forcing_power, previous_body_force_power, seed,
//                                  initial_condition, fftw_wisdom
//   /flow/velocity_hat_{x,y,z}     double [N][N][N/2+1][2]  û (re, im), layout of spectral_grid.hpp
//   /flow/history_{x,y,z}          the same for G^{n−1} (AB2), present when has_history = 1
// Values are written bit-exactly, so a restart continues as if never stopped.
//
// Snapshot (for ParaView/VisIt): NAME.h5 with double [N][N][N] datasets u, v, w, omega_x, omega_y,
// omega_z (and Q when given) stored with x fastest, i.e. dataset index [k][j][i] ↔ point
// (i, j, k)·Δx — the (z, y, x) order XDMF expects — plus NAME.xdmf describing a 3DCoRectMesh with
// origin 0 and spacing Δx, with u, v, w also joined into the vector attribute "velocity".
// All files are written under a temporary name and renamed when complete.
#include <filesystem>
#include <optional>

#include "flow/navier_stokes.hpp"

namespace agglo::flow {

void write_flow_state(const std::filesystem::path& path, const FlowState& state);
// Throws std::runtime_error if the file is missing, unreadable or not a flow-state file.
FlowState read_flow_state(const std::filesystem::path& path);
bool is_flow_state_file(const std::filesystem::path& path);

// Writes NAME.h5 and NAME.xdmf (path without extension). Updates the solver's physical fields.
void write_snapshot(const std::filesystem::path& path_without_extension, NavierStokesSolver& solver,
                    const RealArray* q_field = nullptr);

}  // namespace agglo::flow
