#pragma once
/// \file
/// \brief Which mesh file belongs to which frame: the meshes surfrec writes for a simulation's
/// frames under a configuration hash, a folder holding meshes only, or one mesh file.

#include <filesystem>
#include <string>
#include <vector>

#include "surfrec/io/frame_sequence.hpp"

namespace surfrec::viewer {

/// \brief One frame of a mesh sequence.
struct MeshFrame {
  long long number = 0;              ///< the frame number (from the file name; 0 when it has none)
  std::filesystem::path mesh;        ///< where its mesh is, or will be written when it is computed
  std::filesystem::path particles;   ///< its particle file (empty: the frame cannot be computed here)
};

/// \brief The meshes of a sequence, sorted by frame number.
struct MeshSequence {
  std::filesystem::path folder;    ///< where the meshes are
  std::string config_hash;         ///< the configuration hash in the mesh names (empty: not surfrec's naming)
  std::string description;         ///< one line for messages, e.g. "20 meshes of configuration 4b6d169c"
  std::vector<MeshFrame> frames;   ///< sorted by number
};

/// \brief The meshes surfrec writes for `frames` under `config_hash` in `format` (an extension without
/// the dot), named as batch::mesh_path_for() names them: beside the frames, or in `output_dir`.
/// Whether each mesh exists is not checked here.
MeshSequence meshes_of_frames(const std::vector<io::FrameFile>& frames, const std::string& config_hash,
                              const std::string& format, const std::filesystem::path& output_dir = {});

/// \brief The mesh sequence of a folder holding meshes (e.g. the `--output-dir` of `surfrec batch`):
/// surfrec's meshes `<stem>_surface_<hash>.<ext>` of `config_hash` if there are any, else those of the
/// hash with the most meshes; without surfrec's naming, the largest group of numbered mesh files of
/// one pattern (e.g. `wave_{}.ply`). Only extensions some mesh reader handles count.
/// \throw IoError if `folder` cannot be listed or holds no numbered meshes.
MeshSequence find_mesh_sequence(const std::filesystem::path& folder, const std::string& config_hash);

/// \brief One mesh file as a one-frame sequence (its number from the name when it has one).
/// \throw IoError if no mesh reader handles its extension or it does not exist.
MeshSequence single_mesh(const std::filesystem::path& file);

/// \brief True if some mesh reader handles the extension of `path`.
bool is_mesh_file(const std::filesystem::path& path);

}  // namespace surfrec::viewer
