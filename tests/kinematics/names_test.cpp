#include <catch2/catch.hpp>
#include <random>
#include <string>
#include <vector>

#include "duet/kinematics/names.hpp"

using namespace duet;

TEST_CASE("the edit distance counts insertions, deletions, substitutions and adjacent swaps, ignoring case") {
  CHECK(editDistance("", "") == 0);
  CHECK(editDistance("plan", "plan") == 0);
  CHECK(editDistance("PLAN", "plan") == 0);
  CHECK(editDistance("plna", "plan") == 1);     // one swap
  CHECK(editDistance("pln", "plan") == 1);      // one insertion
  CHECK(editDistance("plaan", "plan") == 1);    // one deletion
  CHECK(editDistance("plon", "plan") == 1);     // one substitution
  CHECK(editDistance("scnee", "scene") == 1);
  CHECK(editDistance("", "bench") == 5);
  CHECK(editDistance("kitten", "sitting") == 3);
  // Laws over random words: symmetric, zero only for equal words (up to case), bounded by the longer length
  // and by the length difference from below.
  const std::uint64_t seed = 17;
  INFO("seed " << seed);
  std::mt19937_64 rng(seed);
  auto word = [&] {
    std::string w(rng() % 7, 'a');
    for (char& c : w) c = static_cast<char>('a' + rng() % 4);
    return w;
  };
  for (int trial = 0; trial < 2000; ++trial) {
    const std::string a = word(), b = word();
    const std::size_t d = editDistance(a, b);
    CHECK(d == editDistance(b, a));
    CHECK((d == 0) == (a == b));
    CHECK(d <= std::max(a.size(), b.size()));
    CHECK(d >= (a.size() > b.size() ? a.size() - b.size() : b.size() - a.size()));
    // One more edit changes the distance by at most one.
    const std::string c = a + "x";
    const std::size_t dc = editDistance(c, b);
    CHECK(dc + 1 >= d);
    CHECK(dc <= d + 1);
  }
}

TEST_CASE("a close name is suggested, an unrelated one is not") {
  const std::vector<std::string> subcommands = {"plan", "demo", "bench", "gen-queries"};
  CHECK(closestName("plna", subcommands) == "plan");
  CHECK(closestName("bnech", subcommands) == "bench");
  CHECK(closestName("gen-querys", subcommands) == "gen-queries");
  CHECK(closestName("xyzzy", subcommands).empty());
  CHECK(closestName("", subcommands).empty());
  CHECK(closestName("p", subcommands).empty());  // one letter: any one-edit match would be a guess
  const std::vector<std::string> fields = {"setup", "scene", "constraint", "start", "goal", "orientation", "options"};
  CHECK(closestName("scnee", fields) == "scene");
  CHECK(closestName("orientaton", fields) == "orientation");
  CHECK(closestName("frobnicate", fields).empty());
  CHECK(didYouMean("time_limt", {"seed", "time_limit"}) == "; did you mean 'time_limit'?");
  CHECK(didYouMean("frobnicate", {"seed", "time_limit"}).empty());
  CHECK(joinNames({"a", "b", "c"}) == "a, b or c");
  CHECK(joinNames({"a", "b"}, " and ") == "a and b");
  CHECK(joinNames({"a"}) == "a");
  CHECK(joinNames({}).empty());
}
