// The parsers of every file format HIGS reads, as fuzz targets: a name, the
// file extension the parser expects, small valid seed files and the parse
// call. Shared by the corpus replay test (fuzz_replay_test.cpp, every CI
// run) and the libFuzzer executables (libfuzzer_main.cpp, clang only).
// (The SDF decoder stands for every weights file: they share one reader.)
// Contract under test: any input ends in success or a higs::Error; no
// crash, no hang, no allocation beyond the memory budget.
#pragma once
#include <functional>
#include <string>
#include <vector>

namespace higs::fuzz {

struct FuzzTarget {
  std::string name;
  std::string extension;  // ".higs", ".ply", ...
  std::vector<std::string> seeds;
  std::function<void(const std::string& path)> parse;  // throws higs::Error on bad input
};

// Every target, seeds generated on the fly (nothing is stored in the tree).
std::vector<FuzzTarget> fuzz_targets();

// Seeded mutation of `seed`: 1-4 of bit flips, byte overwrites with
// boundary values, insertions and deletions of ranges, truncation,
// duplicated chunks and number-like tokens spliced into text.
std::string mutate(const std::string& seed, uint64_t rng_seed);

// Writes `bytes` to `path` and parses it. Returns "" on success or a clean
// higs::Error, else a description of the contract violation; `accepted`
// (when given) tells whether the parser accepted the input.
std::string run_one(const FuzzTarget& target, const std::string& bytes, const std::string& path,
                    bool* accepted = nullptr);

}  // namespace higs::fuzz
