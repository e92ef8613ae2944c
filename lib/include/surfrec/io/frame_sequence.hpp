#pragma once
/// \file
/// \brief Finding the frames of a simulation in a folder (`ParticleData_Fluid_1.bgeo` … `_20.bgeo`).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace surfrec::io {

/// \brief One frame file: its number and path.
struct FrameFile {
  long long number = 0;
  std::filesystem::path path;
};

/// \brief The frames of one naming pattern in a folder, sorted numerically.
/// \ingroup io
struct FrameSequence {
  std::filesystem::path folder;
  std::string pattern;               ///< file name with "{}" for the number, e.g. "ParticleData_Fluid_{}.bgeo"
  std::vector<FrameFile> frames;     ///< sorted by number (2 before 10)
  std::vector<long long> gaps;       ///< numbers missing between the first and the last frame
  std::vector<std::string> other_patterns;  ///< further numbered patterns in the folder (e.g. the same frames as .vtk)
};

/// \brief A file name split into its frame pattern and number.
struct FrameName {
  std::string pattern;  ///< the name with "{}" in place of the number
  long long number = 0;
};

/// \brief How find_frame_sequence() reads one file name: with a `pattern`, the number if the name
/// matches it; with an empty pattern, the pattern and number if the name is a numbered particle
/// file (a registered particle extension, the number right before it; surfrec's own outputs and
/// temporary files excluded). Numbers have at most 15 digits.
/// \return std::nullopt if the name is not a frame
std::optional<FrameName> parse_frame_name(const std::string& file_name, const std::string& pattern = "");

/// \brief Detects the frame sequence in `folder`.
///
/// With an empty `pattern`, the numbered particle files are grouped by the text around the
/// trailing number and the largest group wins (ties: alphabetical); with a pattern such as
/// `ParticleData_Fluid_{}.bgeo`, exactly the files matching it are taken. Numbers may be
/// zero-padded or not.
/// \throw IoError if the folder does not exist or holds no matching particle files.
FrameSequence find_frame_sequence(const std::filesystem::path& folder, const std::string& pattern = "");

/// \brief The frames of find_frame_sequence().
std::vector<FrameFile> find_frames(const std::filesystem::path& folder, const std::string& pattern = "");

/// \brief The frame numbered `number` in `folder`.
/// \throw IoError listing the available frames if there is none with that number.
std::filesystem::path find_frame(const std::filesystem::path& folder, long long number, const std::string& pattern = "");

/// \brief Compact list of frame numbers for messages, e.g. "1-20" or "1-5, 7, 9-12".
std::string describe_frame_numbers(const std::vector<FrameFile>& frames);

/// \brief Parses a frame range "A:B" or "A:B:S" (inclusive; empty A or B means open) or a single
/// number "N", and returns the frames of `frames` it selects.
/// \throw ConfigError (pointer "--frames") for malformed ranges.
std::vector<FrameFile> select_frames(const std::vector<FrameFile>& frames, const std::string& range);

}  // namespace surfrec::io
