#pragma once
/// \file
/// \brief Registering the optional modules a build has, for front ends.

namespace surfrec {

/// \brief Adds the post-processing steps (and, if built with OpenVDB, the `.vdb` format) to their registries.
/// (Every file format, VTK's included, is built into the core library.) Safe to call more than once and from any thread;
/// only the first call registers.
/// \ingroup core
void register_optional_components();

}  // namespace surfrec
