// Replays inputs through a fuzz target's LLVMFuzzerTestOneInput without libFuzzer: the
// seeds and every finding in fuzz/seeds/<target>/, in a normal build (ctest fuzz_seeds_*).
// An input passes when the entry returns (a success or the clean error it catches); a crash,
// an uncaught exception (std::terminate) or a hang (the test's TIMEOUT) fails the test.
// Usage: replay_<target> FILE|DIR ...   (a directory: every regular file in it, sorted)
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const fs::path arg(argv[i]);
    if (fs::is_directory(arg)) {
      std::vector<fs::path> files;
      for (const auto& entry : fs::directory_iterator(arg))
        if (entry.is_regular_file()) files.push_back(entry.path());
      std::sort(files.begin(), files.end());
      inputs.insert(inputs.end(), files.begin(), files.end());
    } else if (fs::is_regular_file(arg)) {
      inputs.push_back(arg);
    } else {
      std::cerr << "replay: " << arg.string() << " is not a file or directory\n";
      return 2;
    }
  }
  if (inputs.empty()) {
    std::cerr << "replay: no inputs\n";
    return 2;
  }
  for (const fs::path& path : inputs) {
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in || fs::file_size(path) != bytes.size()) {
      std::cerr << "replay: cannot read " << path.string() << "\n";
      return 2;
    }
    const auto start = std::chrono::steady_clock::now();
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << "ok: " << path.filename().string() << " (" << bytes.size() << " bytes, " << seconds << " s)\n";
  }
  std::cout << inputs.size() << " inputs replayed\n";
  return 0;
}
