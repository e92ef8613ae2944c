#pragma once
/// \file
/// \brief Finding the frames of a simulation in a folder (`ParticleData_Fluid_1.bgeo` … `_20.bgeo`).

#include <filesystem>
#include <string>
#include <vector>

namespace surfrec::io {

/// \brief One frame file: its number and path.
struct FrameFile {
  long long number = 0;
  std::filesystem::path path;
};

/// \brief The particle files of `folder` whose names end in a number before the extension,
/// grouped by the text around the number; the largest group (ties: first by name) sorted
/// numerically (not lexically: 2 before 10).
/// \throw IoError if the folder does not exist or holds no numbered particle files.
std::vector<FrameFile> find_frames(const std::filesystem::path& folder);

/// \brief The frame numbered `number` in `folder`.
/// \throw IoError listing the available frames if there is none with that number.
std::filesystem::path find_frame(const std::filesystem::path& folder, long long number);

/// \brief Compact list of frame numbers for messages, e.g. "1-20" or "1-5, 7, 9-12".
std::string describe_frame_numbers(const std::vector<FrameFile>& frames);

}  // namespace surfrec::io
