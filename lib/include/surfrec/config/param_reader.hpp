#pragma once
/// \file
/// \brief Reading a component's `"params"` object with defaults, ranges and unknown-key errors.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace surfrec::config {

/// \brief What a component parameter is, for documentation and the viewer's editors.
struct ParamInfo {
  std::string key;
  std::string kind;  ///< "number", "integer", "boolean", "choice", "string_list" or "vector3"
  nlohmann::json default_value;
  double min = 0, max = 0;           ///< allowed range for numbers and integers (vector3: of each component)
  std::vector<std::string> choices;  ///< "choice": the allowed values; "string_list": the allowed names (empty: any)
  std::string description;
  bool min_exclusive = false;        ///< numbers: the range excludes min
  std::string all_value;             ///< "string_list": a single string standing for every name (e.g. "all"), or empty
  bool max_exclusive = false;        ///< numbers: the range excludes max
  /// False for settings that change the speed or memory of a run but not its mesh (SIMD, a memory
  /// budget): config_hash() leaves them out, so output file names do not depend on them.
  bool affects_output = true;
};

/// \brief Reads parameters from a JSON object; every read names its default and range.
///
/// Values outside their range or of the wrong type throw ConfigError with the JSON pointer of the
/// key. finish() throws if the object holds a key that was never read (a typo), listing the valid
/// keys. All reads also record a ParamInfo, so a factory called with `{}` describes itself.
/// \ingroup config
class ParamReader {
 public:
  /// \param params  the `"params"` object (null is treated as empty)
  /// \param pointer JSON pointer of that object, used in messages (e.g. "/kernel/params")
  ParamReader(const nlohmann::json& params, std::string pointer);

  /// \brief A number in [min, max] (`min_exclusive` / `max_exclusive`: without that end).
  double number(const std::string& key, double default_value, double min, double max, const std::string& description,
                bool min_exclusive = false, bool max_exclusive = false);
  /// \brief An integer in [min, max].
  long long integer(const std::string& key, long long default_value, long long min, long long max,
                    const std::string& description);
  bool boolean(const std::string& key, bool default_value, const std::string& description);
  /// \brief One of `choices`.
  std::string choice(const std::string& key, const std::string& default_value, const std::vector<std::string>& choices,
                     const std::string& description);
  /// \brief A non-empty list of distinct, non-empty strings (duplicates are dropped), or the single
  /// string `all_value` (if not empty), which is returned as a one-element list {all_value}.
  /// `allowed` restricts the names (empty: any name).
  std::vector<std::string> string_list(const std::string& key, const std::vector<std::string>& default_value,
                                       const std::string& all_value, const std::vector<std::string>& allowed,
                                       const std::string& description);
  /// \brief An optional point `[x, y, z]` of finite numbers, each in [min, max]. Absent, `null` or
  /// an empty list `[]` mean "not set" (std::nullopt); the default is always "not set" (null).
  std::optional<std::array<double, 3>> vector3(const std::string& key, double min, double max,
                                               const std::string& description);
  /// \brief The JSON pointer of `key` in this object (e.g. "/kernel/params/x"), for a factory's own
  /// ConfigError about a combination of values.
  std::string pointer_of(const std::string& key) const { return pointer_ + "/" + key; }
  /// \brief Marks the parameter `key`, read before, as one that does not change the output
  /// (ParamInfo::affects_output = false): e.g. a SIMD switch whose results are the same bit for bit.
  void mark_output_neutral(const std::string& key);
  /// \throw ConfigError for keys that were not read.
  void finish() const;
  const std::vector<ParamInfo>& infos() const { return infos_; }
  /// \brief Every parameter read so far with its given or default value.
  nlohmann::json effective() const;

 private:
  const nlohmann::json* find(const std::string& key);
  nlohmann::json params_;
  std::string pointer_;
  std::vector<ParamInfo> infos_;
};

}  // namespace surfrec::config
