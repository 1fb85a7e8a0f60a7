/// @file VTK output (XML ImageData, .vti) of LB fields, readable by ParaView.
/// Kept out of the hot headers: only io/vtk.cpp includes VTK.
#pragma once

#include <string>

namespace cellflow::lb {
class LBFluid;
}

namespace cellflow::io {

/// Writes velocity, density and the boundary flag of every node to @p path
/// (a .vti file). The file is written to "<path>.tmp" and renamed, so an
/// interrupted write never leaves a truncated file under the final name.
/// Collective: each rank gives the nodes it owns, rank 0 writes.
/// @throws std::runtime_error (on every rank) if the file cannot be written.
void write_lb_vtk(lb::LBFluid const &fluid, std::string const &path);

} // namespace cellflow::io
