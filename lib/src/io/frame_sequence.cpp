#include "surfrec/io/frame_sequence.hpp"

#include <algorithm>
#include <map>

#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::io {

namespace fs = std::filesystem;

std::vector<FrameFile> find_frames(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw IoError(folder, "is not a folder");
  std::vector<std::string> extensions;
  for (const auto& name : particle_formats().names())
    for (const auto& e : particle_formats().find(name)->extensions()) extensions.push_back(e);
  // pattern (prefix + "{}" + suffix) -> frames
  std::map<std::string, std::vector<FrameFile>> groups;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::string name = display(entry.path().filename());
    const std::string ext = lower_extension(entry.path());
    if (ext.empty() || std::find(extensions.begin(), extensions.end(), ext) == extensions.end()) continue;
    const std::string stem = name.substr(0, name.size() - ext.size());
    std::size_t start = stem.size();
    while (start > 0 && std::isdigit(static_cast<unsigned char>(stem[start - 1]))) --start;
    if (start == stem.size() || stem.size() - start > 15) continue;
    const std::string pattern = stem.substr(0, start) + "{}" + name.substr(stem.size());
    groups[pattern].push_back({std::stoll(stem.substr(start)), entry.path()});
  }
  if (groups.empty()) throw IoError(folder, "contains no numbered particle files (such as ParticleData_Fluid_1.bgeo)");
  auto best = groups.begin();
  for (auto it = groups.begin(); it != groups.end(); ++it)
    if (it->second.size() > best->second.size()) best = it;
  std::vector<FrameFile> frames = best->second;
  std::sort(frames.begin(), frames.end(), [](const FrameFile& a, const FrameFile& b) { return a.number < b.number; });
  return frames;
}

std::string describe_frame_numbers(const std::vector<FrameFile>& frames) {
  std::string out;
  for (std::size_t i = 0; i < frames.size();) {
    std::size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1].number == frames[j].number + 1) ++j;
    if (!out.empty()) out += ", ";
    out += std::to_string(frames[i].number);
    if (j > i) out += "-" + std::to_string(frames[j].number);
    i = j + 1;
  }
  return out;
}

fs::path find_frame(const fs::path& folder, long long number) {
  const auto frames = find_frames(folder);
  for (const auto& f : frames)
    if (f.number == number) return f.path;
  throw IoError(folder, "has no frame " + std::to_string(number) + "; frames present: " + describe_frame_numbers(frames) +
                            " (" + display(frames.front().path.filename()) + " ...)");
}

}  // namespace surfrec::io
