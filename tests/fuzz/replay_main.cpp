// A driver for the fuzz targets when libFuzzer is not in use (GCC builds, CI): runs
// every seed in a corpus folder, then a fixed number of deterministic mutations of the
// seeds (bit flips, byte insertions, deletions, truncations, splices). Coverage-guided
// fuzzing proper is `scripts/fuzz`, with clang's libFuzzer.
//
// usage: fuzz_<target> CORPUS_DIR MUTATIONS
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

struct Rng {  // xorshift64*: reproducible across runs and machines
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  std::uint64_t next() {
    state ^= state >> 12;
    state ^= state << 25;
    state ^= state >> 27;
    return state * 0x2545F4914F6CDD1Dull;
  }
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
};

std::string mutate(std::string s, const std::vector<std::string>& seeds, Rng& rng) {
  const int edits = 1 + static_cast<int>(rng.below(4));
  for (int e = 0; e < edits; ++e) {
    switch (rng.below(6)) {
      case 0:
        if (!s.empty()) s[rng.below(s.size())] ^= static_cast<char>(1u << rng.below(8));
        break;
      case 1: s.insert(rng.below(s.size() + 1), 1, static_cast<char>(rng.below(256))); break;
      case 2:
        if (!s.empty()) s.erase(rng.below(s.size()), 1 + rng.below(8));
        break;
      case 3: s.resize(rng.below(s.size() + 1)); break;
      case 4: {
        const std::string& other = seeds[rng.below(seeds.size())];
        const std::size_t from = rng.below(other.size() + 1);
        s.insert(rng.below(s.size() + 1), other.substr(from, rng.below(64)));
        break;
      }
      default: {  // characters that parsers treat specially
        static const char specials[] = "[]{}\"'=.,#\n\\0-+eE";
        s.insert(rng.below(s.size() + 1), 1, specials[rng.below(sizeof specials - 1)]);
      }
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR MUTATIONS\n", argv[0]);
    return 2;
  }
  std::vector<std::string> seeds;
  for (const auto& entry : std::filesystem::directory_iterator(argv[1])) {
    std::ifstream in(entry.path(), std::ios::binary);
    seeds.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  if (seeds.empty()) {
    std::fprintf(stderr, "%s: no seeds in %s\n", argv[0], argv[1]);
    return 2;
  }
  const long mutations = std::strtol(argv[2], nullptr, 10);
  for (const std::string& seed : seeds)
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(seed.data()), seed.size());
  Rng rng;
  for (long i = 0; i < mutations; ++i) {
    const std::string input = mutate(seeds[rng.below(seeds.size())], seeds, rng);
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
  }
  std::printf("%s: %zu seeds and %ld mutations, no property violated\n", argv[0], seeds.size(),
              mutations);
  return 0;
}
