#pragma once
/// \file
/// \brief Registering the optional modules a build has, for front ends.

namespace surfrec {

/// \brief Adds the OpenMesh post-processing steps (if built with OpenMesh) to their registry.
/// (Every file format, VTK's included, is built into the core library.) Safe to call more than once and from any thread;
/// only the first call registers.
/// \ingroup core
void register_optional_components();

}  // namespace surfrec
