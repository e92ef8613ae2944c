#include "surfrec/io/frame_sequence.hpp"

#include <algorithm>
#include <charconv>
#include <climits>
#include <map>

#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::io {

namespace fs = std::filesystem;

namespace {

// surfrec's own meshes: "<stem>_surface_<8 hex digits>.<ext>" (`surfrec frame`, `batch`) and
// "<stem>_post_<8 hex digits>.<ext>" (`surfrec post`).
bool ends_with_marker_and_hash(const std::string& stem, const std::string& marker) {
  if (stem.size() < marker.size() + 8) return false;
  const std::string tail = stem.substr(stem.size() - 8);
  return stem.compare(stem.size() - 8 - marker.size(), marker.size(), marker) == 0 &&
         std::all_of(tail.begin(), tail.end(), [](unsigned char c) { return std::isxdigit(c); });
}

bool is_surfrec_output(const std::string& stem) {
  return ends_with_marker_and_hash(stem, "_surface_") || ends_with_marker_and_hash(stem, "_post_");
}

// Splits a file name into (pattern with "{}", number) if it is a numbered particle file.
bool numbered_name(const std::string& name, const std::string& ext, std::string& pattern, long long& number) {
  const std::string stem = name.substr(0, name.size() - ext.size());
  if (is_surfrec_output(stem)) return false;
  std::size_t start = stem.size();
  while (start > 0 && std::isdigit(static_cast<unsigned char>(stem[start - 1]))) --start;
  if (start == stem.size() || stem.size() - start > 15) return false;
  pattern = stem.substr(0, start) + "{}" + name.substr(stem.size());
  number = std::stoll(stem.substr(start));
  return true;
}

bool matches_pattern(const std::string& name, const std::string& pattern, long long& number) {
  const auto brace = pattern.find("{}");
  if (brace == std::string::npos) return false;
  const std::string prefix = pattern.substr(0, brace), suffix = pattern.substr(brace + 2);
  if (name.size() <= prefix.size() + suffix.size()) return false;
  if (name.compare(0, prefix.size(), prefix) != 0) return false;
  if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return false;
  const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.empty() || digits.size() > 15 ||
      !std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); }))
    return false;
  number = std::stoll(digits);
  return true;
}

std::vector<std::string> particle_extensions() {
  std::vector<std::string> extensions;
  for (const auto& name : particle_formats().names())
    for (const auto& e : particle_formats().find(name)->extensions()) extensions.push_back(e);
  return extensions;
}

std::optional<FrameName> frame_name(const std::string& name, const std::string& pattern,
                                    const std::vector<std::string>& extensions) {
  FrameName out;
  if (!pattern.empty()) {
    if (!matches_pattern(name, pattern, out.number)) return std::nullopt;
    out.pattern = pattern;
    return out;
  }
  const std::string ext = lower_extension(fs::path(name));
  if (ext.empty() || std::find(extensions.begin(), extensions.end(), ext) == extensions.end()) return std::nullopt;
  if (name.find(".tmp-") != std::string::npos) return std::nullopt;
  if (!numbered_name(name, ext, out.pattern, out.number)) return std::nullopt;
  return out;
}

}  // namespace

std::optional<FrameName> parse_frame_name(const std::string& file_name, const std::string& pattern) {
  return frame_name(file_name, pattern, particle_extensions());
}

FrameSequence find_frame_sequence(const fs::path& folder, const std::string& pattern) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw IoError(folder, "is not a folder");
  if (!pattern.empty() && pattern.find("{}") == std::string::npos)
    throw IoError(folder, "frame pattern \"" + pattern + "\" has no \"{}\" for the frame number");
  const std::vector<std::string> extensions = particle_extensions();
  std::map<std::string, std::vector<FrameFile>> groups;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const auto frame = frame_name(display(entry.path().filename()), pattern, extensions);
    if (frame) groups[frame->pattern].push_back({frame->number, entry.path()});
  }
  if (groups.empty())
    throw IoError(folder, pattern.empty() ? "contains no numbered particle files (such as ParticleData_Fluid_1.bgeo)"
                                          : "contains no files matching \"" + pattern + "\"");
  auto best = groups.begin();
  for (auto it = groups.begin(); it != groups.end(); ++it)
    if (it->second.size() > best->second.size()) best = it;
  FrameSequence seq;
  seq.folder = folder;
  seq.pattern = best->first;
  seq.frames = best->second;
  std::sort(seq.frames.begin(), seq.frames.end(), [](const FrameFile& a, const FrameFile& b) { return a.number < b.number; });
  for (std::size_t i = 1; i < seq.frames.size(); ++i)
    for (long long n = seq.frames[i - 1].number + 1; n < seq.frames[i].number && seq.gaps.size() < 1000; ++n)
      seq.gaps.push_back(n);
  for (const auto& [p, files] : groups)
    if (p != seq.pattern) seq.other_patterns.push_back(p + " (" + std::to_string(files.size()) + " files)");
  return seq;
}

std::vector<FrameFile> find_frames(const fs::path& folder, const std::string& pattern) {
  return find_frame_sequence(folder, pattern).frames;
}

std::string describe_frame_numbers(const std::vector<FrameFile>& frames) {
  std::string out;
  for (std::size_t i = 0; i < frames.size();) {
    std::size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1].number == frames[j].number + 1) ++j;
    if (!out.empty()) out.append(", ");
    out.append(std::to_string(frames[i].number));
    if (j > i) out.append("-").append(std::to_string(frames[j].number));
    i = j + 1;
  }
  return out;
}

fs::path find_frame(const fs::path& folder, long long number, const std::string& pattern) {
  const auto frames = find_frames(folder, pattern);
  for (const auto& f : frames)
    if (f.number == number) return f.path;
  throw IoError(folder, "has no frame " + std::to_string(number) + "; frames present: " + describe_frame_numbers(frames) +
                            " (" + display(frames.front().path.filename()) + " ...)");
}

std::vector<FrameFile> select_frames(const std::vector<FrameFile>& frames, const std::string& range) {
  if (range.empty()) return frames;
  auto parse = [&](const std::string& text, long long fallback) {
    if (text.empty()) return fallback;
    long long v = 0;
    auto [ptr, err] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (err != std::errc() || ptr != text.data() + text.size())
      throw ConfigError("--frames", "\"" + range + "\" is not a frame range such as 5, 1:20 or 1:20:2");
    return v;
  };
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= range.size(); ++i)
    if (i == range.size() || range[i] == ':') parts.push_back(range.substr(start, i - start)), start = i + 1;
  if (parts.size() > 3) throw ConfigError("--frames", "\"" + range + "\" has more than three parts (A:B:S)");
  long long first, last, step = 1;
  if (parts.size() == 1) {
    first = last = parse(parts[0], 0);
  } else {
    first = parse(parts[0], LLONG_MIN);
    last = parse(parts[1], LLONG_MAX);
    if (parts.size() == 3) step = parse(parts[2], 1);
  }
  if (step < 1) throw ConfigError("--frames", "step must be at least 1 in \"" + range + "\"");
  if (first > last) throw ConfigError("--frames", "empty range \"" + range + "\" (first > last)");
  std::vector<FrameFile> out;
  for (const auto& f : frames)
    if (f.number >= first && f.number <= last &&
        (first == LLONG_MIN ||  // the difference taken unsigned: it may exceed LLONG_MAX
         (static_cast<unsigned long long>(f.number) - static_cast<unsigned long long>(first)) %
                 static_cast<unsigned long long>(step) ==
             0))
      out.push_back(f);
  return out;
}

}  // namespace surfrec::io
