// The JSON configuration: parsing it (depth and size limits, syntax errors), validating it and
// building the pipeline, then `--set` overrides. Input layout: lines starting with "#set " come
// first and are overrides (the rest of the line is the assignment); the remainder is the file.
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_common.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  std::size_t pos = 0;
  while (text.compare(pos, 5, "#set ") == 0) {
    const std::size_t eol = text.find('\n', pos);
    const std::size_t end = eol == std::string::npos ? text.size() : eol;
    overrides.push_back(text.substr(pos + 5, end - pos - 5));
    pos = eol == std::string::npos ? text.size() : eol + 1;
  }
  const std::string_view file(text.data() + pos, text.size() - pos);
  nlohmann::json config;
  try {
    config = surfrec::config::parse_json_text(file, "fuzz.json");
  } catch (const surfrec::Error&) {
    config = nlohmann::json::object();
  }
  for (const auto& o : overrides) {
    try {
      surfrec::config::apply_override(config, o);
    } catch (const surfrec::Error&) {
    }
  }
  try {
    const surfrec::config::Settings settings = surfrec::config::build_settings(config);
    surfrec::config::config_hash(settings.effective);
  } catch (const surfrec::Error&) {
  }
  return 0;
}
