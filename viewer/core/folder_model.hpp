#pragma once
/// \file
/// \brief The simulation folder the viewer shows: its frame sequence, the selected frame, and the
/// directory listing behind the folder browser.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "surfrec/io/frame_sequence.hpp"

namespace surfrec::viewer {

/// \brief One sub-folder in a directory listing.
struct DirectoryEntry {
  std::string name;             ///< file name of the folder
  std::filesystem::path path;   ///< full path
};

/// \brief What the folder browser shows for one directory.
struct DirectoryListing {
  std::filesystem::path folder;            ///< the listed folder (absolute, normalised)
  std::vector<DirectoryEntry> subfolders;  ///< sorted by name, hidden folders left out
  std::size_t frames = 0;                  ///< frames of the sequence detected in `folder` itself
  std::string pattern;                     ///< their file pattern (empty when none)
  std::string error;                       ///< why the folder could not be listed (empty: fine)
};

/// \brief Lists the sub-folders of `folder` and counts the frames in it. Never throws.
DirectoryListing list_directory(const std::filesystem::path& folder);

/// \brief Number of frames detected in `folder` (0 when none or unreadable). Never throws.
std::size_t count_frames(const std::filesystem::path& folder);

/// \brief The opened folder, its frames and the selected frame.
///
/// Failures (no such folder, no frames, no such frame number) never throw: the method returns
/// false, error() says why, and the previous folder and selection stay as they were.
class FolderModel {
 public:
  /// \brief Detects the frame sequence of `folder` (optional `pattern` with "{}") and selects its first frame.
  bool open(const std::filesystem::path& folder, const std::string& pattern = "");
  /// \brief Scans the opened folder again (new frames written by the simulator), keeping the selection if possible.
  bool refresh();
  /// \brief Forgets the folder (nothing is open afterwards).
  void close();
  /// \brief True once a folder with frames was opened.
  bool is_open() const { return !sequence_.frames.empty(); }
  /// \brief The opened folder (empty when none).
  const std::filesystem::path& folder() const { return sequence_.folder; }
  /// \brief The detected sequence (pattern, frames, gaps).
  const io::FrameSequence& sequence() const { return sequence_; }
  /// \brief The frames, sorted by number.
  const std::vector<io::FrameFile>& frames() const { return sequence_.frames; }
  /// \brief Number of frames.
  std::size_t frame_count() const { return sequence_.frames.size(); }

  /// \brief Selects the frame numbered `number`; false (and an error listing the frames) if there is none.
  bool select_number(long long number);
  /// \brief Selects the frame at position `index` of frames(); false when out of range.
  bool select_index(std::size_t index);
  /// \brief Moves the selection by `delta` positions, clamped to the sequence; false when nothing is open.
  bool step(int delta);
  /// \brief Position of the selected frame in frames().
  std::optional<std::size_t> selected_index() const { return selected_; }
  /// \brief The selected frame (number and file).
  std::optional<io::FrameFile> selected() const;

  /// \brief One line for the status bar, e.g. "/data/dam — 20 frames (1-20), pattern ParticleData_Fluid_{}.bgeo".
  std::string summary() const;
  /// \brief The last failure (empty after a success).
  const std::string& error() const { return error_; }

 private:
  io::FrameSequence sequence_;
  std::optional<std::size_t> selected_;
  std::string error_;
};

}  // namespace surfrec::viewer
