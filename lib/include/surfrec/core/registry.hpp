#pragma once
/// \file
/// \brief A name → factory table, one per extension point, keyed by the JSON `"type"` string.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>


namespace surfrec {

namespace config {
class ParamReader;
}

/// \brief Joins names as "a, b, c" for error messages.
std::string join_names(const std::vector<std::string>& names);

/// \brief Factories of one interface `I`, keyed by name.
///
/// Each entry builds an instance from its `"params"` object, read through a config::ParamReader
/// (which records defaults and ranges, and afterwards rejects keys the factory did not read).
/// \ingroup core
template <class I>
class Registry {
 public:
  using Factory = std::function<std::unique_ptr<I>(config::ParamReader& params)>;

  struct Entry {
    std::string name;
    std::string description;  ///< one line shown in `--help` and the viewer
    Factory factory;
  };

  /// \brief Adds (or replaces) an entry.
  void add(std::string name, std::string description, Factory factory) {
    entries_[name] = Entry{name, std::move(description), std::move(factory)};
  }
  bool contains(const std::string& name) const { return entries_.count(name) != 0; }
  /// \brief All names in alphabetical order.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& [name, entry] : entries_) out.push_back(name);
    return out;
  }
  const Entry* find(const std::string& name) const {
    auto it = entries_.find(name);
    return it == entries_.end() ? nullptr : &it->second;
  }

 private:
  std::map<std::string, Entry> entries_;
};

}  // namespace surfrec
