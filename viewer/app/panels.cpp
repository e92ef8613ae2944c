// The ImGui panels: simulation (folder, frame, config, run), parameters, sequence (batch/Slurm),
// view (camera, styles, particles, legend), metrics, messages and the status bar.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "imgui.h"
#include "imgui_stdlib.h"
#include "surfrec/config/config.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/frame_sequence.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "view/color_map.hpp"
#include "viewer_ui.hpp"

namespace surfrec::viewer {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr float left_width = 390.f, right_width = 340.f;

const ImVec4 error_color{1.f, 0.45f, 0.4f, 1.f}, warning_color{1.f, 0.8f, 0.3f, 1.f}, dim_color{0.7f, 0.7f, 0.7f, 1.f};

std::string megabytes(std::uint64_t bytes) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f MB", static_cast<double>(bytes) / (1024.0 * 1024.0));
  return b;
}

void help_marker(const std::string& text) {
  if (text.empty()) return;
  ImGui::SameLine();
  ImGui::TextDisabled("(?)");
  if (ImGui::IsItemHovered()) {
    ImGui::BeginTooltip();
    ImGui::PushTextWrapPos(ImGui::GetFontSize() * 30.f);
    ImGui::TextUnformatted(text.c_str());
    ImGui::PopTextWrapPos();
    ImGui::EndTooltip();
  }
}

// A combo over `items`; returns true and sets `selected` when the user picks another.
bool combo(const char* label, std::string& selected, const std::vector<std::string>& items) {
  bool changed = false;
  if (ImGui::BeginCombo(label, selected.c_str())) {
    for (const auto& item : items) {
      const bool is_selected = item == selected;
      if (ImGui::Selectable(item.c_str(), is_selected) && !is_selected) {
        selected = item;
        changed = true;
      }
      if (is_selected) ImGui::SetItemDefaultFocus();
    }
    ImGui::EndCombo();
  }
  return changed;
}

// One editor for a parameter described by ParamInfo, bound to a dotted path of the config.
void param_editor(ConfigModel& config, const std::string& path, const config::ParamInfo& info) {
  json value = config.get(path);
  if (value.is_null()) value = info.default_value;
  const std::string label = info.key + "##" + path;
  if (info.kind == "boolean") {
    bool b = value.is_boolean() ? value.get<bool>() : false;
    if (ImGui::Checkbox(label.c_str(), &b)) config.set(path, b);
  } else if (info.kind == "integer") {
    int i = value.is_number() ? value.get<int>() : 0;
    if (ImGui::InputInt(label.c_str(), &i)) {
      i = static_cast<int>(std::clamp<double>(i, info.min, info.max));
      config.set(path, i);
    }
  } else if (info.kind == "number") {
    double d = value.is_number() ? value.get<double>() : 0.0;
    if (ImGui::InputDouble(label.c_str(), &d, 0.0, 0.0, "%.6g")) config.set(path, d);
  } else if (info.kind == "choice") {
    std::string s = value.is_string() ? value.get<std::string>() : "";
    if (combo(label.c_str(), s, info.choices)) config.set(path, s);
  } else if (info.kind == "string_list") {
    // Comma-separated names, committed with Enter; the "all" word alone stands for every name.
    std::string text;
    if (value.is_string()) text = value.get<std::string>();
    if (value.is_array())
      for (const auto& name : value) text += (text.empty() ? "" : ", ") + (name.is_string() ? name.get<std::string>() : name.dump());
    if (ImGui::InputText(label.c_str(), &text, ImGuiInputTextFlags_EnterReturnsTrue)) {
      json list = json::array();
      std::stringstream in(text);
      std::string name;
      while (std::getline(in, name, ',')) {
        const auto first = name.find_first_not_of(' '), last = name.find_last_not_of(' ');
        if (first != std::string::npos) list.push_back(name.substr(first, last - first + 1));
      }
      if (list.size() == 1 && !info.all_value.empty() && list[0] == info.all_value) config.set(path, info.all_value);
      else config.set(path, list);
    }
  } else if (info.kind == "vector3") {
    // The checkbox sets the point or clears it (null: not set); the fields apply with Enter.
    bool set = value.is_array() && value.size() == 3;
    double xyz[3] = {0, 0, 0};
    for (std::size_t k = 0; set && k < 3; ++k) xyz[k] = value[k].is_number() ? value[k].get<double>() : 0.0;
    if (ImGui::Checkbox(("##set" + path).c_str(), &set)) config.set(path, set ? json{xyz[0], xyz[1], xyz[2]} : json());
    ImGui::SameLine();
    const bool disabled = !set;
    if (disabled) ImGui::BeginDisabled();
    if (ImGui::InputScalarN(label.c_str(), ImGuiDataType_Double, xyz, 3, nullptr, nullptr, "%.6g",
                            ImGuiInputTextFlags_EnterReturnsTrue))
      config.set(path, json{xyz[0], xyz[1], xyz[2]});
    if (disabled) ImGui::EndDisabled();
  } else {
    ImGui::Text("%s = %s", info.key.c_str(), value.dump().c_str());
  }
  std::string help = info.description;
  if (info.kind == "number" || info.kind == "integer") {
    std::ostringstream range;
    range << " " << (info.min_exclusive ? "(" : "[") << info.min << ", " << info.max
          << (info.max_exclusive ? ")" : "]") << ", default " << info.default_value.dump();
    help += range.str();
  }
  if (info.kind == "string_list") {
    std::string names;
    for (const auto& c : info.choices) names += (names.empty() ? "" : ", ") + c;
    help += "; comma-separated" + (names.empty() ? std::string() : ", from: " + names) +
            (info.all_value.empty() ? std::string() : "; or \"" + info.all_value + "\"") + "; Enter to apply";
  }
  if (!info.affects_output) help += " (changes the speed, not the mesh)";
  help_marker(help);
}

void draw_browser(ViewerUi& ui) {
  FolderBrowser& b = ui.browser;
  if (!b.open) return;
  ImGui::SetNextWindowSize(ImVec2(520, 460), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowPos(ImVec2(left_width + 20, 40), ImGuiCond_FirstUseEver);
  if (!ImGui::Begin("Open simulation folder", &b.open)) {
    ImGui::End();
    return;
  }
  ImGui::TextWrapped("%s", io::display(b.listing.folder).c_str());
  if (ImGui::Button("Up") && b.listing.folder.has_parent_path()) b.show(b.listing.folder.parent_path());
  ImGui::SameLine();
  if (ImGui::Button("Home")) b.show(fs::current_path());
  ImGui::SameLine();
  if (b.listing.frames > 0) {
    if (ImGui::Button("Open this folder")) {
      ui.app.open_folder(b.listing.folder);
      ui.folder_field = io::display(b.listing.folder);
      b.open = false;
    }
    ImGui::SameLine();
    ImGui::Text("%zu frames (%s)", b.listing.frames, b.listing.pattern.c_str());
  } else {
    ImGui::TextDisabled("no frames here");
  }
  if (!b.listing.error.empty()) ImGui::TextColored(error_color, "%s", b.listing.error.c_str());
  ImGui::Separator();
  ImGui::BeginChild("folders");
  std::optional<fs::path> enter;
  for (std::size_t i = 0; i < b.listing.subfolders.size(); ++i) {
    const auto& e = b.listing.subfolders[i];
    const std::size_t frames = i < b.frame_counts.size() ? b.frame_counts[i] : 0;
    std::string label = e.name + "/";
    if (frames > 0) label += "   [" + std::to_string(frames) + " frames]";
    if (ImGui::Selectable(label.c_str(), false, ImGuiSelectableFlags_AllowDoubleClick) ) enter = e.path;
  }
  ImGui::EndChild();
  if (enter) b.show(*enter);
  ImGui::End();
}

void draw_simulation(ViewerUi& ui) {
  Application& app = ui.app;
  FolderModel& folder = app.folder();
  ImGui::TextWrapped("%s", folder.summary().c_str());
  ImGui::InputText("##folder", &ui.folder_field);
  ImGui::SameLine();
  if (ImGui::Button("Open")) app.open_path(ui.folder_field);
  ImGui::SameLine();
  if (ImGui::Button("Browse...")) ui.browser.show(ui.folder_field.empty() ? fs::current_path() : fs::path(ui.folder_field));

  if (folder.is_open()) {
    const auto selected = folder.selected();
    int number = selected ? static_cast<int>(selected->number) : 0;
    ImGui::SetNextItemWidth(120);
    if (ImGui::InputInt("frame", &number, 1, 10, ImGuiInputTextFlags_EnterReturnsTrue)) app.select_frame(number);
    ImGui::SameLine();
    if (ImGui::ArrowButton("##prev", ImGuiDir_Left)) app.step_frame(-1);
    ImGui::SameLine();
    if (ImGui::ArrowButton("##next", ImGuiDir_Right)) app.step_frame(1);
    int index = static_cast<int>(folder.selected_index().value_or(0));
    const int last = static_cast<int>(folder.frame_count()) - 1;
    const std::string slider_text = selected ? "frame " + std::to_string(selected->number) : "-";
    if (ImGui::SliderInt("##frameslider", &index, 0, std::max(0, last), slider_text.c_str()))
      folder.select_index(static_cast<std::size_t>(std::clamp(index, 0, std::max(0, last))));
    if (ImGui::Button("Rescan folder")) {  // new frames, and meshes written by other programs
      folder.refresh();
      app.player().cache().rescan();
    }
  }

  ImGui::Separator();
  ImGui::Text("Configuration");
  ImGui::InputText("##config", &ui.config_field);
  ImGui::SameLine();
  if (ImGui::Button("Load")) app.load_config(ui.config_field);
  ImGui::SameLine();
  if (ImGui::Button("Save")) app.save_config(ui.config_field);
  if (ImGui::Button("Defaults")) app.config().reset_to_defaults();
  ImGui::SameLine();
  ImGui::TextDisabled("hash %s", app.config().validation().ok ? app.config().validation().hash.c_str() : "(invalid)");

  ImGui::Separator();
  bool auto_rerun = app.auto_rerun();
  if (ImGui::Checkbox("Re-run on change", &auto_rerun)) app.set_auto_rerun(auto_rerun);
  ImGui::SameLine();
  if (ImGui::Button("Run (space)")) app.rerun();
  ImGui::SameLine();
  const bool busy = app.job().state() != ReconstructionJob::State::idle;
  if (!busy) ImGui::BeginDisabled();
  if (ImGui::Button("Cancel")) app.cancel();
  if (!busy) ImGui::EndDisabled();
  const ProgressSnapshot p = app.job().progress();
  const auto state = app.job().state();
  std::string overlay;
  float fraction = 0.f;
  if (state == ReconstructionJob::State::running) {
    overlay = p.stage.empty() ? "starting" : p.stage;
    const double f = p.fraction();
    if (f >= 0) {
      fraction = static_cast<float>(f);
      char b[16];
      std::snprintf(b, sizeof b, " %.0f%%", 100 * f);
      overlay += b;
    } else {
      fraction = static_cast<float>(std::fmod(ImGui::GetTime() * 0.5, 1.0));
    }
  } else if (state == ReconstructionJob::State::waiting) {
    overlay = "waiting for more changes";
  } else {
    overlay = "idle";
  }
  ImGui::ProgressBar(fraction, ImVec2(-1, 0), overlay.c_str());
  if (!app.reconstruction_error().empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, error_color);
    ImGui::TextWrapped("%s", app.reconstruction_error().c_str());
    ImGui::PopStyleColor();
  }
}

void draw_parameters(ViewerUi& ui) {
  ConfigModel& config = ui.app.config();
  for (const auto& info : config::top_level_params()) param_editor(config, info.key, info);

  for (const auto slot : all_component_slots) {
    ImGui::PushID(slot_key(slot));
    std::string type = config.component_type(slot);
    if (combo(slot_key(slot), type, component_types(slot))) config.set_component_type(slot, type);
    help_marker(component_description(slot, type));
    ImGui::Indent();
    for (const auto& info : config.params(slot)) param_editor(config, std::string(slot_key(slot)) + ".params." + info.key, info);
    ImGui::Unindent();
    ImGui::PopID();
  }

  ImGui::Separator();
  ImGui::Text("Particle filter");
  help_marker("particles left out of the reconstruction: outside the box (world units), or droplets with fewer "
              "than min_neighbors neighbours within the kernel support");
  ImGui::Indent();
  for (const auto& info : config::particle_filter_params()) param_editor(config, "particle_filter." + info.key, info);
  ImGui::Unindent();

  ImGui::Separator();
  ImGui::Text("Post-processing");
  const auto steps = post_step_types();
  if (steps.empty()) ImGui::TextDisabled("not available in this build");
  for (std::size_t i = 0; i < config.post_step_count(); ++i) {
    ImGui::PushID(static_cast<int>(i));
    std::string type = config.post_step_type(i);
    if (combo(("step " + std::to_string(i + 1)).c_str(), type, steps)) config.set_post_step_type(i, type);
    ImGui::SameLine();
    if (ImGui::SmallButton("^")) config.move_post_step(i, true);
    ImGui::SameLine();
    if (ImGui::SmallButton("v")) config.move_post_step(i, false);
    ImGui::SameLine();
    const bool remove = ImGui::SmallButton("x");
    ImGui::Indent();
    if (!remove)
      for (const auto& info : config.post_step_params_at(i))
        param_editor(config, "postprocess." + std::to_string(i) + ".params." + info.key, info);
    ImGui::Unindent();
    ImGui::PopID();
    if (remove) {
      config.remove_post_step(i);
      break;
    }
  }
  if (!steps.empty()) {
    std::string add = "add step...";
    if (combo("##addstep", add, steps)) config.add_post_step(add);
  }

  ImGui::Separator();
  std::vector<std::string> formats;
  for (const auto& ext : io::mesh_formats().writable_extensions()) formats.push_back(ext.substr(1));
  const json fmt = config.get("output.format");
  std::string format = fmt.is_string() ? fmt.get<std::string>() : "vtk";
  if (combo("mesh format", format, formats)) config.set("output.format", format);
  const json bin = config.get("output.binary");
  bool binary = bin.is_boolean() ? bin.get<bool>() : true;
  if (ImGui::Checkbox("binary mesh files", &binary)) config.set("output.binary", binary);

  const Validation& v = config.validation();
  if (!v.ok) {
    ImGui::PushStyleColor(ImGuiCol_Text, error_color);
    ImGui::TextWrapped("invalid: %s", v.message.c_str());
    ImGui::PopStyleColor();
  }
}

void draw_sequence(ViewerUi& ui) {
  Application& app = ui.app;
  ImGui::SetNextItemWidth(120);
  ImGui::InputInt("threads", &app.batch_threads);
  app.batch_threads = std::clamp(app.batch_threads, 1, 4096);
  ImGui::SameLine();
  ImGui::Checkbox("force", &app.batch_force);
  help_marker("redo frames whose mesh is already current");
  ImGui::Checkbox("write Slurm script instead", &app.batch_writes_slurm);
  if (app.batch_writes_slurm) {
    auto& c = app.cluster;
    ImGui::Indent();
    ImGui::InputText("account", &c.account);
    ImGui::InputText("partition", &c.partition);
    ImGui::InputText("time", &c.time);
    ImGui::InputText("mem per cpu", &c.mem_per_cpu);
    ImGui::InputInt("cpus per task", &c.cpus_per_task);
    c.cpus_per_task = std::max(1, c.cpus_per_task);
    ImGui::InputInt("max array size", &c.max_array_size);
    c.max_array_size = std::max(1, c.max_array_size);
    if (ImGui::InputText("modules", &ui.modules_field)) {
      c.modules.clear();
      std::stringstream in(ui.modules_field);
      std::string m;
      while (std::getline(in, m, ','))
        if (m.find_first_not_of(' ') != std::string::npos) c.modules.push_back(m.substr(m.find_first_not_of(' ')));
    }
    std::string exe = io::display(app.surfrec_executable);
    if (ImGui::InputText("surfrec binary", &exe)) app.surfrec_executable = exe;
    ImGui::Unindent();
  }
  const BatchProgress p = app.batch().progress();
  if (p.running) {
    if (ImGui::Button("Cancel batch")) app.batch().cancel();
  } else if (ImGui::Button(app.batch_writes_slurm ? "Write Slurm scripts" : "Run batch over all frames")) {
    app.start_batch();
  }
  char overlay[64];
  std::snprintf(overlay, sizeof overlay, "%zu / %zu frames, %zu failed", p.finished, p.total, p.failed);
  ImGui::ProgressBar(p.total ? static_cast<float>(p.finished) / static_cast<float>(p.total) : 0.f, ImVec2(-1, 0), overlay);
  if (!p.last.empty()) ImGui::TextDisabled("%s", p.last.c_str());
  if (app.last_slurm()) ImGui::TextWrapped("script: %s", io::display(app.last_slurm()->array_script).c_str());
}

ImU32 status_color(FrameStatus status) {
  switch (status) {
    case FrameStatus::not_computed: return IM_COL32(70, 70, 74, 255);
    case FrameStatus::on_disk: return IM_COL32(60, 90, 140, 255);
    case FrameStatus::queued: return IM_COL32(150, 130, 60, 255);
    case FrameStatus::loading: return IM_COL32(230, 160, 40, 255);
    case FrameStatus::ready: return IM_COL32(70, 170, 90, 255);
    case FrameStatus::failed: return IM_COL32(210, 70, 60, 255);
  }
  return IM_COL32(0, 0, 0, 255);
}

// One cell per frame coloured by its status, the play head marked; clicking or dragging scrubs.
void timeline(SequencePlayer& player) {
  const std::vector<FrameStatus> statuses = player.cache().statuses();
  if (statuses.empty()) return;
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  const float width = std::max(50.f, ImGui::GetContentRegionAvail().x), height = 18.f;
  ImGui::InvisibleButton("##timeline", ImVec2(width, height));
  const float cell = width / static_cast<float>(statuses.size());
  if (ImGui::IsItemActive()) {
    const float x = std::clamp(ImGui::GetIO().MousePos.x - origin.x, 0.f, width - 1.f);
    const auto index = static_cast<std::size_t>(x / cell);
    if (index != player.position()) player.seek(std::min(index, statuses.size() - 1));
  }
  ImDrawList* draw = ImGui::GetWindowDrawList();
  for (std::size_t i = 0; i < statuses.size(); ++i) {
    const float x0 = origin.x + cell * static_cast<float>(i);
    const float gap = cell > 4.f ? 1.f : 0.f;
    draw->AddRectFilled(ImVec2(x0, origin.y), ImVec2(x0 + cell - gap, origin.y + height), status_color(statuses[i]));
  }
  const float head = origin.x + cell * (static_cast<float>(player.position()) + 0.5f);
  draw->AddTriangleFilled(ImVec2(head - 5, origin.y - 2), ImVec2(head + 5, origin.y - 2), ImVec2(head, origin.y + 6),
                          IM_COL32(255, 255, 255, 255));
  draw->AddLine(ImVec2(head, origin.y), ImVec2(head, origin.y + height), IM_COL32(255, 255, 255, 255), 2.f);
  if (ImGui::IsItemHovered()) {
    const float x = std::clamp(ImGui::GetIO().MousePos.x - origin.x, 0.f, width - 1.f);
    const auto index = std::min(static_cast<std::size_t>(x / cell), statuses.size() - 1);
    ImGui::SetTooltip("frame %lld: %s", player.sequence().frames[index].number, status_name(statuses[index]));
  }
}

void draw_playback_controls(ViewerUi& ui) {
  Application& app = ui.app;
  SequencePlayer& player = app.player();
  Playback& playback = player.playback();
  if (ImGui::Button("|<")) player.seek(0);
  ImGui::SameLine();
  if (ImGui::Button("<")) app.step_frame(-1);
  ImGui::SameLine();
  if (ImGui::Button(playback.playing() ? "Pause (space)" : "Play (space)", ImVec2(110, 0))) playback.toggle();
  ImGui::SameLine();
  if (ImGui::Button(">")) app.step_frame(1);
  ImGui::SameLine();
  if (ImGui::Button(">|")) player.seek(player.sequence().frames.size() - 1);
  float fps = static_cast<float>(playback.fps());
  ImGui::SetNextItemWidth(120);
  if (ImGui::InputFloat("fps", &fps, 1.f, 10.f, "%.1f")) playback.set_fps(fps);
  ImGui::SameLine();
  bool loop = playback.loop();
  if (ImGui::Checkbox("loop", &loop)) playback.set_loop(loop);
  ImGui::SameLine();
  bool backward = playback.direction() < 0;
  if (ImGui::Checkbox("backward", &backward)) playback.set_direction(backward ? -1 : 1);

  timeline(player);
  int index = static_cast<int>(player.position());
  const int last = static_cast<int>(player.sequence().frames.size()) - 1;
  const MeshFrame* frame = player.frame();
  const std::string label = frame ? "frame " + std::to_string(frame->number) : "-";
  if (ImGui::SliderInt("##scrub", &index, 0, std::max(0, last), label.c_str()))
    player.seek(static_cast<std::size_t>(std::clamp(index, 0, std::max(0, last))));
  if (playback.playing())
    ImGui::TextDisabled("%.1f frames/s%s", playback.measured_fps(), playback.waiting() ? ", waiting for the next mesh" : "");
}

void draw_frame_status(ViewerUi& ui) {
  Application& app = ui.app;
  SequencePlayer& player = app.player();
  const MeshFrame* frame = player.frame();
  if (!frame) return;
  const FrameState state = player.state();
  ImGui::Text("frame %lld: %s", frame->number, status_name(state.status));
  if (state.status == FrameStatus::ready) {
    ImGui::SameLine();
    ImGui::TextDisabled("(%zu triangles, %s)", player.mesh() ? player.mesh()->triangle_count() : 0,
                        megabytes(state.bytes).c_str());
  }
  if (state.status == FrameStatus::failed) ImGui::TextColored(error_color, "%s", state.error.c_str());
  ImGui::TextDisabled("%s", io::display(frame->mesh.filename()).c_str());
  if (app.meshes_only()) return;
  const bool busy = app.job().state() != ReconstructionJob::State::idle;
  if (state.status == FrameStatus::not_computed || state.status == FrameStatus::failed) {
    if (busy) ImGui::BeginDisabled();
    if (ImGui::Button("Compute this frame")) app.compute_shown_frame();
    if (busy) ImGui::EndDisabled();
    ImGui::SameLine();
  }
  const std::size_t missing = player.missing_frames().size();
  const bool batch_running = app.batch().progress().running;
  if (missing > 0 && !batch_running) {
    if (ImGui::Button(("Compute missing frames (" + std::to_string(missing) + ")").c_str())) app.compute_missing_frames();
  } else if (batch_running) {
    const BatchProgress p = app.batch().progress();
    ImGui::TextDisabled("computing: %zu / %zu frames", p.finished, p.total);
  }
}

void draw_cache(ViewerUi& ui) {
  SequenceCache& cache = ui.app.player().cache();
  const auto counters = cache.counters();
  const auto statuses = cache.statuses();
  const auto ready = static_cast<std::size_t>(std::count(statuses.begin(), statuses.end(), FrameStatus::ready));
  ImGui::Text("in memory   %zu frames, %s of %s", ready, megabytes(cache.bytes_cached()).c_str(),
              megabytes(cache.byte_limit()).c_str());
  const std::size_t reads = counters.loads + counters.failures;
  ImGui::TextDisabled("%zu read (%.0f ms each), %zu evicted, %zu failed", counters.loads,
                      reads ? 1000 * counters.read_seconds / static_cast<double>(reads) : 0.0, counters.evictions,
                      counters.failures);
  ImGui::SetNextItemWidth(120);
  if (ImGui::InputFloat("memory MB", &ui.cache_mb, 0.f, 0.f, "%.0f", ImGuiInputTextFlags_EnterReturnsTrue)) {
    ui.cache_mb = std::max(1.f, ui.cache_mb);
    cache.set_byte_limit(static_cast<std::uint64_t>(static_cast<double>(ui.cache_mb) * 1024 * 1024));
  }
  help_marker("meshes kept in memory; the ones farthest from the play head are dropped first (Enter to apply)");
  int prefetch = static_cast<int>(cache.prefetch());
  ImGui::SetNextItemWidth(120);
  if (ImGui::InputInt("load ahead", &prefetch)) cache.set_prefetch(static_cast<std::size_t>(std::max(0, prefetch)));
  help_marker("frames read ahead of the play head, in the play direction");
}

void draw_playback(ViewerUi& ui) {
  Application& app = ui.app;
  if (!app.meshes_only()) {
    bool on = app.view_source() == ViewSource::meshes;
    if (!app.folder().is_open()) ImGui::BeginDisabled();
    if (ImGui::Checkbox("Play the computed meshes", &on)) app.show_computed_meshes(on);
    if (!app.folder().is_open()) ImGui::EndDisabled();
    help_marker("show the meshes written for the current configuration hash instead of reconstructing; frames not "
                "computed yet are marked and can be computed from here");
  }
  if (app.view_source() != ViewSource::meshes) {
    ImGui::TextDisabled("open a simulation folder, a folder of meshes or a mesh file");
    return;
  }
  if (!app.player().is_open()) return;
  ImGui::TextWrapped("%s", app.player().sequence().description.c_str());
  draw_playback_controls(ui);
  draw_frame_status(ui);
  ImGui::Separator();
  draw_cache(ui);
}

// In the meshes view, a frame without a mesh (or still loading) is said so in the middle of the view.
void draw_view_notice(ViewerUi& ui) {
  if (ui.app.view_source() != ViewSource::meshes || !ui.app.player().frame()) return;
  const FrameState state = ui.app.player().state();
  if (state.status == FrameStatus::ready) return;
  const std::string text = "frame " + std::to_string(ui.app.player().frame()->number) + ": " + status_name(state.status);
  const ImVec2 size = ImGui::CalcTextSize(text.c_str());
  const ImVec2 centre((ui.view_left + ui.view_right) / 2, (ui.view_top + ui.view_bottom) / 2);
  ImDrawList* draw = ImGui::GetForegroundDrawList();
  draw->AddRectFilled(ImVec2(centre.x - size.x / 2 - 10, centre.y - size.y / 2 - 6),
                      ImVec2(centre.x + size.x / 2 + 10, centre.y + size.y / 2 + 6), IM_COL32(20, 20, 24, 200), 4.f);
  draw->AddText(ImVec2(centre.x - size.x / 2, centre.y - size.y / 2),
                state.status == FrameStatus::failed ? IM_COL32(255, 115, 100, 255) : IM_COL32(230, 230, 230, 255),
                text.c_str());
}

void legend(const DisplayOptions& d) {
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  const float width = ImGui::GetContentRegionAvail().x, height = 16.f;
  try {
    const auto table = color_map_table(d.color_map);
    const int steps = 32;
    for (int i = 0; i < steps; ++i) {
      const auto a = table[static_cast<std::size_t>(i * (color_map_table_size - 1) / steps)];
      const auto b = table[static_cast<std::size_t>((i + 1) * (color_map_table_size - 1) / steps)];
      const ImU32 ca = IM_COL32(a[0], a[1], a[2], 255), cb = IM_COL32(b[0], b[1], b[2], 255);
      const float x0 = origin.x + width * static_cast<float>(i) / steps, x1 = origin.x + width * static_cast<float>(i + 1) / steps;
      draw->AddRectFilledMultiColor(ImVec2(x0, origin.y), ImVec2(x1, origin.y + height), ca, cb, cb, ca);
    }
  } catch (const std::exception&) {
  }
  ImGui::Dummy(ImVec2(width, height));
  ImGui::Text("%.4g", d.range_min);
  char max_text[32];
  std::snprintf(max_text, sizeof max_text, "%.4g", d.range_max);
  ImGui::SameLine(std::max(0.f, width - ImGui::CalcTextSize(max_text).x));
  ImGui::TextUnformatted(max_text);
}

void draw_view(ViewerUi& ui) {
  DisplayOptions& d = ui.app.display();
  CameraState s = ui.camera.state();
  bool camera_changed = false;
  camera_changed |= ImGui::InputFloat3("target", &s.target.x, "%.4f");
  camera_changed |= ImGui::InputFloat("distance", &s.distance, 0.f, 0.f, "%.4f");
  camera_changed |= ImGui::InputFloat("yaw", &s.yaw_degrees, 5.f, 45.f, "%.2f");
  camera_changed |= ImGui::InputFloat("pitch", &s.pitch_degrees, 5.f, 45.f, "%.2f");
  camera_changed |= ImGui::InputFloat("fov", &s.fov_degrees, 1.f, 10.f, "%.1f");
  if (camera_changed) ui.camera.set_state(s);
  if (ImGui::Button("Reset view (R)")) ui.camera.reset();
  ImGui::SameLine();
  if (ImGui::Button("Fit")) ui.fit_requested = true;
  ImGui::SameLine();
  if (ImGui::Button("Screenshot")) ui.screenshot_requested = true;
  ImGui::InputText("png", &ui.screenshot_field);

  ImGui::Separator();
  ImGui::Checkbox("mesh (M)", &d.show_mesh);
  ImGui::SameLine();
  ImGui::Checkbox("wireframe (W)", &d.wireframe);
  ImGui::SameLine();
  ImGui::Checkbox("flat (F)", &d.flat_shading);
  ImGui::SliderFloat("opacity", &d.opacity, 0.05f, 1.f, "%.2f");

  ImGui::Separator();
  int mode = static_cast<int>(d.particles);
  ImGui::Text("particles (P)");
  ImGui::SameLine();
  ImGui::RadioButton("off", &mode, 0);
  ImGui::SameLine();
  ImGui::RadioButton("spheres", &mode, 1);
  ImGui::SameLine();
  ImGui::RadioButton("gaussians", &mode, 2);
  d.particles = static_cast<ParticleMode>(mode);
  ImGui::SliderFloat("radius x r", &d.particle_scale, 0.1f, 4.f, "%.2f");
  if (!ui.color_attributes.empty()) combo("colour by", d.color_attribute, ui.color_attributes);
  combo("colour map", d.color_map, color_map_names());
  ImGui::Checkbox("auto range", &d.auto_range);
  if (!d.auto_range) {
    ImGui::InputFloat("min", &d.range_min, 0.f, 0.f, "%.4g");
    ImGui::InputFloat("max", &d.range_max, 0.f, 0.f, "%.4g");
  }
  if (d.particles != ParticleMode::hidden) legend(d);
  if (ui.uploading) ImGui::ProgressBar(ui.upload_fraction, ImVec2(-1, 0), "uploading to GPU");
}

void draw_metrics(ViewerUi& ui) {
  if (ui.app.view_source() == ViewSource::meshes) {  // the mesh on screen is the sequence's, read from disk
    const auto mesh = ui.app.player().mesh();
    const MeshFrame* frame = ui.app.player().frame();
    if (!mesh || !frame) {
      ImGui::TextDisabled("no mesh shown");
      return;
    }
    ImGui::Text("frame       %lld", frame->number);
    ImGui::Text("vertices    %zu", mesh->vertex_count());
    ImGui::Text("triangles   %zu", mesh->triangle_count());
    ImGui::TextWrapped("mesh %s", io::display(frame->mesh.filename()).c_str());
    return;
  }
  const auto r = ui.app.current();
  if (!r) {
    ImGui::TextDisabled("no reconstruction yet");
    return;
  }
  const auto& s = r->frame_result.stats;
  ImGui::Text("frame       %lld", r->frame);
  ImGui::Text("particles   %zu", s.particles);
  if (s.particle_filter.particles_in != s.particles)
    ImGui::Text("filtered    %zu by the box, %zu droplets", s.particle_filter.particles_filtered_box,
                s.particle_filter.droplets);
  ImGui::Text("vertices    %zu", s.vertices);
  ImGui::Text("triangles   %zu", s.triangles);
  ImGui::Text("peak RAM    %s", megabytes(s.peak_rss_bytes).c_str());
  ImGui::Text("total       %.3f s", r->frame_result.seconds);
  if (ImGui::BeginTable("stages", 3, ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV)) {
    ImGui::TableSetupColumn("stage");
    ImGui::TableSetupColumn("seconds");
    ImGui::TableSetupColumn("triangles");
    ImGui::TableHeadersRow();
    for (const auto& st : s.stages) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(st.name.c_str());
      ImGui::TableNextColumn();
      ImGui::Text("%.3f", st.seconds);
      ImGui::TableNextColumn();
      if (st.triangles) ImGui::Text("%zu", st.triangles);
    }
    ImGui::EndTable();
  }
  ImGui::TextWrapped("mesh %s", io::display(r->mesh_path.filename()).c_str());
  ImGui::TextDisabled("config hash %s", r->config_hash.c_str());
}

void draw_messages(ViewerUi& ui, float y, float height) {
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  ImGui::SetNextWindowPos(ImVec2(left_width, y), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(std::max(200.f, display.x - left_width - right_width), height), ImGuiCond_FirstUseEver);
  if (ImGui::Begin("Messages")) {
    if (ImGui::SmallButton("Clear")) ui.app.clear_messages();
    ImGui::BeginChild("log");
    for (const auto& m : ui.app.messages()) {
      const ImVec4 color = m.level == Message::Level::error     ? error_color
                           : m.level == Message::Level::warning ? warning_color
                                                                : dim_color;
      ImGui::PushStyleColor(ImGuiCol_Text, color);
      ImGui::TextWrapped("%s", m.text.c_str());
      ImGui::PopStyleColor();
    }
    if (ImGui::GetScrollY() >= ImGui::GetScrollMaxY() - 1) ImGui::SetScrollHereY(1.f);
    ImGui::EndChild();
  }
  ImGui::End();
}

void draw_status_bar(ViewerUi& ui) {
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  const float height = ImGui::GetFrameHeight() + 4;
  ImGui::SetNextWindowPos(ImVec2(0, display.y - height));
  ImGui::SetNextWindowSize(ImVec2(display.x, height));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings |
                                 ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav;
  if (ImGui::Begin("##status", nullptr, flags)) {
    const auto selected = ui.app.folder().selected();
    ImGui::Text("%s  |  frame %s  |  %s", ui.app.folder().summary().c_str(),
                selected ? std::to_string(selected->number).c_str() : "-",
                ui.app.job().state() == ReconstructionJob::State::running ? "reconstructing" : "ready");
  }
  ImGui::End();
}

}  // namespace

void FolderBrowser::show(const fs::path& dir) {
  open = true;
  listing = list_directory(dir);
  folder = listing.folder;
  frame_counts.clear();
  for (const auto& e : listing.subfolders) frame_counts.push_back(count_frames(e.path));
}

float ViewerUi::view_aspect() const {
  const float width = view_right - view_left, height = view_bottom - view_top;
  return width > 0 && height > 0 ? width / height : 1.f;
}

void ViewerUi::fit_camera() {
  const auto r = app.current();
  const auto sequence_mesh = app.view_source() == ViewSource::meshes ? app.player().mesh() : nullptr;
  if (!r && !sequence_mesh) return;
  Aabb box;
  if (sequence_mesh) {
    for (const auto& v : sequence_mesh->vertices) box.extend(v);
  } else if (r->mesh && !r->mesh->vertices.empty()) {
    for (const auto& v : r->mesh->vertices) box.extend(v);
  } else if (r->particles && r->particles->size() > 0) {
    box = r->particles->bounds();
  }
  if (box.empty()) return;
  if (!(view_right > view_left && view_bottom > view_top)) {  // before the first layout: fit once it is known
    fit_requested = true;
    return;
  }
  camera.fit(box.min, box.max, view_aspect());
  camera_fitted = true;
}

void handle_drop(ViewerUi& ui, const fs::path& path) {
  if (io::lower_extension(path) == ".json") {
    if (ui.app.load_config(path)) ui.config_field = io::display(path);
    return;
  }
  // A simulation folder, a folder of meshes, a mesh file, or a particle file (its folder at that frame).
  if (ui.app.open_path(path))
    ui.folder_field = io::display(ui.app.folder().is_open() ? ui.app.folder().folder() : path);
}

void draw_panels(ViewerUi& ui) {
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  const float status_height = ImGui::GetFrameHeight() + 4;
  const float messages_height = 150.f;

  ImGui::SetNextWindowPos(ImVec2(0, 0), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(left_width, display.y - status_height), ImGuiCond_FirstUseEver);
  // The 3D view fills the space between the two side panels (wherever the user moved them).
  float left_edge = 0, right_edge = display.x;
  const bool left_open = ImGui::Begin("surfrec");
  left_edge = ImGui::GetWindowPos().x + ImGui::GetWindowSize().x;
  if (left_open) {
    ImGui::PushItemWidth(-150.f);  // room for the labels
    if (ImGui::CollapsingHeader("Simulation", ImGuiTreeNodeFlags_DefaultOpen)) draw_simulation(ui);
    if (ImGui::CollapsingHeader("Playback", ImGuiTreeNodeFlags_DefaultOpen)) draw_playback(ui);
    if (ImGui::CollapsingHeader("Parameters", ImGuiTreeNodeFlags_DefaultOpen)) draw_parameters(ui);
    if (ImGui::CollapsingHeader("Whole sequence", ImGuiTreeNodeFlags_DefaultOpen)) draw_sequence(ui);
    ImGui::PopItemWidth();
  }
  ImGui::End();

  ImGui::SetNextWindowPos(ImVec2(display.x - right_width, 0), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(right_width, display.y - status_height), ImGuiCond_FirstUseEver);
  const bool right_open = ImGui::Begin("View and metrics");
  right_edge = ImGui::GetWindowPos().x;
  if (right_open) {
    ImGui::PushItemWidth(-100.f);
    if (ImGui::CollapsingHeader("View", ImGuiTreeNodeFlags_DefaultOpen)) draw_view(ui);
    if (ImGui::CollapsingHeader("Metrics", ImGuiTreeNodeFlags_DefaultOpen)) draw_metrics(ui);
    ImGui::PopItemWidth();
  }
  ImGui::End();

  ui.view_left = std::max(0.f, left_edge);
  ui.view_right = std::min(display.x, right_edge);
  if (ui.view_right - ui.view_left < 100.f) ui.view_left = 0, ui.view_right = display.x;  // panels overlap
  ui.view_top = 0;
  ui.view_bottom = display.y - status_height;

  draw_messages(ui, display.y - status_height - messages_height, messages_height);
  draw_view_notice(ui);
  draw_browser(ui);
  draw_status_bar(ui);
}

}  // namespace surfrec::viewer
