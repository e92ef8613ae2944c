// Frame naming: file names read against a pattern or detected, the frame-range parser of --frames
// and the compact number lists of messages. Input lines: pattern, range, then file names.
#include <cstdint>
#include <string>
#include <vector>

#include "surfrec/core/error.hpp"
#include "surfrec/io/frame_sequence.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> lines;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i)
    if (i == text.size() || text[i] == '\n') lines.push_back(text.substr(start, i - start)), start = i + 1;
  const std::string pattern = lines.size() > 0 ? lines[0] : "";
  const std::string range = lines.size() > 1 ? lines[1] : "";
  std::vector<surfrec::io::FrameFile> frames;
  for (std::size_t k = 2; k < lines.size(); ++k) {
    for (const std::string& p : {pattern, std::string()}) {
      const auto frame = surfrec::io::parse_frame_name(lines[k], p);
      if (!frame) continue;
      if (frame->number < 0 || frame->pattern.find("{}") == std::string::npos) __builtin_trap();
      frames.push_back({frame->number, lines[k]});
    }
  }
  try {
    const auto selected = surfrec::io::select_frames(frames, range);
    if (selected.size() > frames.size()) __builtin_trap();
    surfrec::io::describe_frame_numbers(selected);
  } catch (const surfrec::Error&) {
  }
  surfrec::io::describe_frame_numbers(frames);
  return 0;
}
