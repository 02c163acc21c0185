// Fuzz target: the recording parser over arbitrary bytes (a damaged or foreign file).
// Properties: never crashes or throws; every accepted record holds 1 to 64 bytes.
#include <cstdint>
#include <string_view>

#include "fuzz_require.hpp"

#include "arkiosk/tracker/recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto recording = arkiosk::tracker::parse_recording(text, "fuzz.aktrec");
  if (recording) {
    for (const auto& r : recording->reports)
      fuzz_require(!r.bytes.empty() && r.bytes.size() <= 64, "a record holds 1 to 64 bytes");
  } else {
    fuzz_require(recording.error().message.rfind("fuzz.aktrec:", 0) == 0, "error names the input");
  }
  return 0;
}
