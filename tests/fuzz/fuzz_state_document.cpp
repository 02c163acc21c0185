// Fuzz target: the state-document parser over arbitrary bytes.
// Properties: never crashes or throws; an accepted document has the asked-for kind and
// a positive schema version; a rejected one has a message that names the input.
#include <cstdint>
#include <string_view>

#include "fuzz_require.hpp"

#include "arkiosk/core/state_store.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto doc = arkiosk::parse_state_document(text, "fuzz.json", "camera_calibration");
  if (doc) {
    fuzz_require(doc->kind == "camera_calibration", "kind is the one asked for");
    fuzz_require(doc->schema >= 1, "schema version is positive");
  } else {
    fuzz_require(doc.error().message.rfind("fuzz.json:", 0) == 0, "error names the input");
  }
  return 0;
}
