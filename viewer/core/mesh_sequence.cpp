#include "core/mesh_sequence.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>
#include <tuple>
#include <system_error>

#include "surfrec/batch/frame_job.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"

namespace surfrec::viewer {

namespace fs = std::filesystem;

namespace {

constexpr const char* surface_marker = "_surface_";
constexpr std::size_t hash_digits = 8;

// A mesh file name read as a member of a sequence.
struct NumberedMesh {
  std::string group;       // what the members of one sequence share
  std::string hash;        // surfrec's configuration hash (empty: not surfrec's naming)
  long long number = 0;
};

bool is_hex(const std::string& text) {
  return std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isxdigit(c); });
}

// Splits "<text><digits>" into text and number; false without trailing digits (or more than 15).
bool trailing_number(const std::string& stem, std::string& text, long long& number) {
  std::size_t start = stem.size();
  while (start > 0 && std::isdigit(static_cast<unsigned char>(stem[start - 1]))) --start;
  if (start == stem.size() || stem.size() - start > 15) return false;
  text = stem.substr(0, start);
  number = std::stoll(stem.substr(start));
  return true;
}

std::optional<NumberedMesh> read_name(const fs::path& file) {
  const std::string name = io::display(file.filename());
  if (name.find(".tmp-") != std::string::npos || !is_mesh_file(file)) return std::nullopt;
  const std::string ext = io::lower_extension(file);
  const std::string stem = name.substr(0, name.size() - ext.size());
  NumberedMesh out;
  const std::size_t marker = std::string(surface_marker).size();
  if (stem.size() > marker + hash_digits && stem.compare(stem.size() - hash_digits - marker, marker, surface_marker) == 0 &&
      is_hex(stem.substr(stem.size() - hash_digits))) {
    out.hash = stem.substr(stem.size() - hash_digits);
    const std::string base = stem.substr(0, stem.size() - hash_digits - marker);
    std::string text;
    if (!trailing_number(base, text, out.number)) return std::nullopt;
    out.group = text + "{}" + surface_marker + out.hash + ext;
    return out;
  }
  std::string text;
  if (!trailing_number(stem, text, out.number)) return std::nullopt;
  out.group = text + "{}" + ext;
  return out;
}

struct Group {
  std::string hash;
  std::vector<MeshFrame> frames;
};

// The group to show: the configuration's hash first, then surfrec's meshes, then the most members.
const Group* pick_group(const std::map<std::string, Group>& groups, const std::string& config_hash) {
  const Group* best = nullptr;
  auto rank = [&](const Group& g) {
    return std::make_tuple(!config_hash.empty() && g.hash == config_hash, !g.hash.empty(), g.frames.size());
  };
  for (const auto& [name, group] : groups)  // alphabetical: the first of equal rank wins
    if (!best || rank(group) > rank(*best)) best = &group;
  return best;
}

std::string plural(std::size_t n, const char* word) { return std::to_string(n) + " " + word + (n == 1 ? "" : "es"); }

}  // namespace

bool is_mesh_file(const fs::path& path) {
  try {
    io::mesh_formats().for_path(path, false);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

MeshSequence meshes_of_frames(const std::vector<io::FrameFile>& frames, const std::string& config_hash,
                              const std::string& format, const fs::path& output_dir) {
  MeshSequence seq;
  seq.config_hash = config_hash;
  for (const auto& f : frames)
    seq.frames.push_back({f.number, batch::mesh_path_for(f.path, output_dir, config_hash, format), f.path});
  if (!frames.empty()) seq.folder = seq.frames.front().mesh.parent_path();
  seq.description = std::to_string(frames.size()) + " frames, meshes of configuration " + config_hash;
  return seq;
}

MeshSequence find_mesh_sequence(const fs::path& folder, const std::string& config_hash) {
  std::error_code ec;
  fs::directory_iterator it(folder, fs::directory_options::skip_permission_denied, ec);
  if (ec) throw IoError(folder, "cannot list the folder: " + ec.message());
  std::map<std::string, Group> groups;
  for (const fs::directory_iterator end; it != end; it.increment(ec)) {
    if (ec) throw IoError(folder, "cannot list the folder: " + ec.message());
    std::error_code type_ec;
    if (!it->is_regular_file(type_ec)) continue;
    const auto named = read_name(it->path());
    if (!named) continue;
    Group& g = groups[named->group];
    g.hash = named->hash;
    g.frames.push_back({named->number, it->path(), {}});
  }
  const Group* group = pick_group(groups, config_hash);
  if (!group) throw IoError(folder, "holds no numbered mesh files (e.g. frame_1_surface_4b6d169c.vtk or wave_1.ply)");
  MeshSequence seq;
  seq.folder = folder;
  seq.config_hash = group->hash;
  seq.frames = group->frames;
  std::sort(seq.frames.begin(), seq.frames.end(), [](const MeshFrame& a, const MeshFrame& b) { return a.number < b.number; });
  seq.description = plural(seq.frames.size(), "mesh") +
                    (seq.config_hash.empty() ? std::string() : " of configuration " + seq.config_hash) + " in " +
                    io::display(folder);
  return seq;
}

MeshSequence single_mesh(const fs::path& file) {
  if (!is_mesh_file(file)) io::mesh_formats().for_path(file, false);  // throws, listing the extensions
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw IoError(file, "no such mesh file");
  MeshSequence seq;
  seq.folder = file.parent_path();
  MeshFrame frame{0, file, {}};
  if (const auto named = read_name(file)) {
    frame.number = named->number;
    seq.config_hash = named->hash;
  }
  seq.frames.push_back(frame);
  seq.description = "mesh " + io::display(file);
  return seq;
}

}  // namespace surfrec::viewer
