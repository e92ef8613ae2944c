#include "core/folder_model.hpp"

#include <algorithm>
#include <exception>
#include <system_error>

#include "surfrec/io/file_util.hpp"

namespace surfrec::viewer {

namespace fs = std::filesystem;

namespace {

fs::path normalised(const fs::path& folder) {
  std::error_code ec;
  fs::path p = fs::absolute(folder, ec);
  if (ec) p = folder;
  p = p.lexically_normal();
  // "a/b/" → "a/b" so that filename() and parent_path() behave.
  if (p.has_parent_path() && p.filename().empty()) p = p.parent_path();
  return p;
}

}  // namespace

std::size_t count_frames(const fs::path& folder) {
  try {
    return io::find_frame_sequence(folder).frames.size();
  } catch (const std::exception&) {
    return 0;
  }
}

DirectoryListing list_directory(const fs::path& folder) {
  DirectoryListing listing;
  listing.folder = normalised(folder);
  std::error_code ec;
  if (!fs::is_directory(listing.folder, ec)) {
    listing.error = io::display(listing.folder) + " is not a folder";
    return listing;
  }
  fs::directory_iterator it(listing.folder, fs::directory_options::skip_permission_denied, ec);
  if (ec) {
    listing.error = "cannot list " + io::display(listing.folder) + ": " + ec.message();
    return listing;
  }
  for (const fs::directory_iterator end; it != end; it.increment(ec)) {
    if (ec) break;
    std::error_code type_ec;
    if (!it->is_directory(type_ec)) continue;
    const std::string name = io::display(it->path().filename());
    if (name.empty() || name[0] == '.') continue;
    listing.subfolders.push_back({name, it->path()});
  }
  std::sort(listing.subfolders.begin(), listing.subfolders.end(),
            [](const DirectoryEntry& a, const DirectoryEntry& b) { return a.name < b.name; });
  try {
    const io::FrameSequence seq = io::find_frame_sequence(listing.folder);
    listing.frames = seq.frames.size();
    listing.pattern = seq.pattern;
  } catch (const std::exception&) {
    listing.frames = 0;
  }
  return listing;
}

bool FolderModel::open(const fs::path& folder, const std::string& pattern) {
  try {
    io::FrameSequence seq = io::find_frame_sequence(normalised(folder), pattern);
    sequence_ = std::move(seq);
    selected_ = sequence_.frames.empty() ? std::nullopt : std::optional<std::size_t>(0);
    error_.clear();
    return true;
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  }
}

void FolderModel::close() {
  sequence_ = {};
  selected_.reset();
  error_.clear();
}

bool FolderModel::refresh() {
  if (sequence_.folder.empty()) return false;
  const std::optional<io::FrameFile> before = selected();
  const fs::path folder = sequence_.folder;
  try {
    io::FrameSequence seq = io::find_frame_sequence(folder, sequence_.pattern);
    sequence_ = std::move(seq);
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  }
  error_.clear();
  selected_ = sequence_.frames.empty() ? std::nullopt : std::optional<std::size_t>(0);
  if (before) select_number(before->number);
  return true;
}

bool FolderModel::select_number(long long number) {
  if (!is_open()) {
    error_ = "no folder is open; open a simulation folder first";
    return false;
  }
  const auto& frames = sequence_.frames;
  const auto it = std::find_if(frames.begin(), frames.end(), [&](const io::FrameFile& f) { return f.number == number; });
  if (it == frames.end()) {
    error_ = "frame " + std::to_string(number) + " is not in " + io::display(sequence_.folder) + " (frames present: " +
             io::describe_frame_numbers(frames) + ")";
    return false;
  }
  selected_ = static_cast<std::size_t>(it - frames.begin());
  error_.clear();
  return true;
}

bool FolderModel::select_index(std::size_t index) {
  if (index >= sequence_.frames.size()) {
    error_ = "frame index " + std::to_string(index) + " is out of range (" + std::to_string(sequence_.frames.size()) +
             " frames)";
    return false;
  }
  selected_ = index;
  error_.clear();
  return true;
}

bool FolderModel::step(int delta) {
  if (!is_open() || !selected_) return false;
  const long long last = static_cast<long long>(sequence_.frames.size()) - 1;
  const long long target = std::clamp(static_cast<long long>(*selected_) + delta, 0LL, last);
  return select_index(static_cast<std::size_t>(target));
}

std::optional<io::FrameFile> FolderModel::selected() const {
  if (!selected_) return std::nullopt;
  return sequence_.frames[*selected_];
}

std::string FolderModel::summary() const {
  if (!is_open()) return "no folder open";
  return io::display(sequence_.folder) + " - " + std::to_string(sequence_.frames.size()) + " frames (" +
         io::describe_frame_numbers(sequence_.frames) + "), " + sequence_.pattern;
}

}  // namespace surfrec::viewer
