#pragma once
/// \file
/// \brief The viewer's state as one object: folder, configuration, reconstruction and batch jobs,
/// display settings and the message log. The UI reads everything from here and forwards input;
/// update() is called once per UI frame.

#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/batch_job.hpp"
#include "core/config_model.hpp"
#include "core/folder_model.hpp"
#include "core/reconstruction_job.hpp"
#include "core/sequence_player.hpp"
#include "surfrec/components.hpp"

namespace surfrec::viewer {

using surfrec::register_optional_components;  ///< the same registration as the CLI's (surfrec/components.hpp)

/// \brief One line in the message panel.
struct Message {
  enum class Level { info, warning, error };
  Level level = Level::info;
  std::string text;
  std::uint64_t serial = 0;  ///< increases with every message
};

/// \brief How particles are drawn.
enum class ParticleMode { hidden, spheres, gaussians };

/// \brief Display settings (the renderer's styles are built from these).
struct DisplayOptions {
  bool show_mesh = true;
  bool wireframe = false;
  bool flat_shading = false;
  float opacity = 1.f;                     ///< mesh opacity in (0, 1]
  ParticleMode particles = ParticleMode::hidden;
  float particle_scale = 1.f;              ///< drawn radius in multiples of the particle radius
  std::string color_attribute = "velocity";
  std::string color_map = "cool_warm";
  bool auto_range = true;                  ///< colour range from the data's min/max
  float range_min = 0.f, range_max = 1.f;
};

/// \brief What the 3D view shows.
enum class ViewSource {
  reconstruction,  ///< the frame reconstructed in the viewer (re-run on changes)
  meshes,          ///< the meshes on disk, played as a sequence (see SequencePlayer)
};

/// \brief Construction options (tests inject a clock and a short debounce).
struct ApplicationOptions {
  Clock clock = std::chrono::steady_clock::now;  ///< debounce and playback
  std::chrono::milliseconds debounce{300};
  bool auto_rerun = true;  ///< re-run when the frame or a parameter changes
};

/// \brief The whole viewer state.
class Application {
 public:
  explicit Application(ApplicationOptions options = {});

  FolderModel& folder() { return folder_; }                 ///< the opened folder
  const FolderModel& folder() const { return folder_; }     ///< the opened folder
  ConfigModel& config() { return config_; }                 ///< the configuration being edited
  const ConfigModel& config() const { return config_; }     ///< the configuration being edited
  ReconstructionJob& job() { return job_; }                 ///< the frame reconstruction
  BatchJob& batch() { return batch_; }                      ///< the sequence batch
  DisplayOptions& display() { return display_; }            ///< display settings

  /// \brief Opens a simulation folder; errors become messages. Selects its first frame.
  bool open_folder(const std::filesystem::path& folder);
  /// \brief Opens what `path` is: a simulation folder (open_folder), a folder of meshes or a mesh
  /// file (open_meshes), or a particle file (its folder, at that frame). Errors become messages.
  bool open_path(const std::filesystem::path& path);
  /// \brief Plays the meshes of a folder (those of the configuration's hash where there are several,
  /// see find_mesh_sequence) or one mesh file; no particle folder is open then.
  bool open_meshes(const std::filesystem::path& path);
  /// \brief What the 3D view shows.
  ViewSource view_source() const { return source_; }
  /// \brief With a simulation folder open, shows its computed meshes of the current configuration
  /// (following the hash as parameters change) instead of reconstructing, or goes back.
  void show_computed_meshes(bool on);
  /// \brief True when the meshes were opened without their simulation folder (nothing to compute).
  bool meshes_only() const { return meshes_only_; }
  /// \brief The mesh sequence being played.
  SequencePlayer& player() { return player_; }
  /// \brief The mesh sequence being played.
  const SequencePlayer& player() const { return player_; }
  /// \brief Reconstructs the frame at the play head (a frame not computed yet); its mesh joins the sequence.
  bool compute_shown_frame();
  /// \brief Runs a batch over the frames of the sequence that have no mesh yet.
  bool compute_missing_frames();
  /// \brief Selects a frame by number; errors become messages.
  bool select_frame(long long number);
  /// \brief Moves the frame selection by `delta`.
  bool step_frame(int delta);
  /// \brief Loads a JSON configuration; errors become messages and the current one stays.
  bool load_config(const std::filesystem::path& path);
  /// \brief Saves the effective configuration.
  bool save_config(const std::filesystem::path& path);

  /// \brief Whether changes re-run the reconstruction automatically.
  bool auto_rerun() const { return auto_rerun_; }
  /// \brief Turns automatic re-runs on or off.
  void set_auto_rerun(bool on) { auto_rerun_ = on; }
  /// \brief Reconstructs the selected frame now (no debounce).
  void rerun();
  /// \brief Cancels the running reconstruction.
  void cancel();
  /// \brief Per UI frame: starts debounced re-runs, collects results and batch outcomes.
  void update();

  /// \brief The newest successful reconstruction (what the viewport shows), or null.
  std::shared_ptr<const ReconstructionResult> current() const { return current_; }
  /// \brief The newest finished reconstruction of any status, or null.
  std::shared_ptr<const ReconstructionResult> last_finished() const { return last_; }
  /// \brief Error of the newest reconstruction or of validating the config ("" when fine).
  const std::string& reconstruction_error() const { return reconstruction_error_; }

  /// \brief Threads of a batch (default: all hardware threads).
  int batch_threads = default_thread_count();
  /// \brief Write Slurm scripts instead of running the batch.
  bool batch_writes_slurm = false;
  /// \brief Redo frames whose mesh is current.
  bool batch_force = false;
  /// \brief Cluster settings for the Slurm scripts (initialised from the config's "cluster").
  batch::ClusterSettings cluster;
  /// \brief The surfrec executable named in Slurm scripts.
  std::filesystem::path surfrec_executable;
  /// \brief Runs the batch (or writes the Slurm scripts) over all frames of the folder.
  bool start_batch();
  /// \brief The last batch outcome, if any.
  const std::optional<BatchOutcome>& last_batch() const { return last_batch_; }
  /// \brief The files of the last Slurm job written, if any.
  const std::optional<SlurmFiles>& last_slurm() const { return last_slurm_; }

  /// \brief Adds a message.
  void post(Message::Level level, std::string text);
  /// \brief The message log, oldest first (at most 200 kept).
  const std::deque<Message>& messages() const { return messages_; }
  /// \brief Empties the log.
  void clear_messages() { messages_.clear(); }
  /// \brief True if a message of level error was posted since the last clear.
  bool has_error() const;

 private:
  std::optional<ReconstructionRequest> make_request();
  void update_meshes();
  void follow_configuration();
  void take_reconstruction_result();
  void take_batch_outcome();
  FolderModel folder_;
  ConfigModel config_;
  ReconstructionJob job_;
  BatchJob batch_;
  DisplayOptions display_;
  bool auto_rerun_ = true;
  // What was last handed to the job: the selected file and the config revision.
  std::filesystem::path requested_input_;
  std::uint64_t requested_revision_ = 0;
  std::uint64_t reported_invalid_revision_ = 0;
  std::shared_ptr<const ReconstructionResult> current_, last_;
  std::string reconstruction_error_;
  std::optional<BatchOutcome> last_batch_;
  std::optional<SlurmFiles> last_slurm_;
  std::deque<Message> messages_;
  std::uint64_t message_serial_ = 0;
  SequencePlayer player_;
  ViewSource source_ = ViewSource::reconstruction;
  bool meshes_only_ = false;
  std::string meshes_key_;            // folder, frames, hash and format the sequence was built for
  std::size_t synced_selection_ = 0;  // the folder selection last matched to the play head
  std::size_t batch_finished_seen_ = 0;
};

}  // namespace surfrec::viewer
