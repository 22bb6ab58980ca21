// The docs' code snippets are copies of regions of examples/ (which CI builds and runs): this test keeps them equal.
// In a docs page, a line "<!-- snippet: examples/FILE.cpp NAME -->" must be followed by a ```cpp block equal to the
// lines between the two "// [NAME]" markers of that example.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {
std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::string region(const fs::path& file, const std::string& name) {
  const auto lines = lines_of(file);
  const std::string marker = "// [" + name + "]";
  std::string out;
  bool inside = false;
  for (const auto& l : lines) {
    if (l == marker) {
      if (inside) return out;
      inside = true;
      continue;
    }
    if (inside) out += l + "\n";
  }
  return "<region " + name + " not found in " + file.string() + ">";
}
}  // namespace

TEST(Docs, SnippetsEqualTheExamplesTheyComeFrom) {
  const fs::path root = GMOPT_SOURCE_DIR;
  std::size_t snippets = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root / "docs")) {
    if (entry.path().extension() != ".md") continue;
    const auto lines = lines_of(entry.path());
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const std::string tag = "<!-- snippet: ";
      if (lines[i].rfind(tag, 0) != 0) continue;
      std::istringstream spec(lines[i].substr(tag.size()));
      std::string file, name;
      spec >> file >> name;
      ASSERT_LT(i + 1, lines.size());
      ASSERT_EQ(lines[i + 1], "```cpp") << entry.path() << ":" << i + 2;
      std::string block;
      std::size_t j = i + 2;
      for (; j < lines.size() && lines[j] != "```"; ++j) block += lines[j] + "\n";
      EXPECT_EQ(block, region(root / file, name)) << entry.path() << ":" << i + 1 << " differs from " << file;
      ++snippets;
    }
  }
  EXPECT_GE(snippets, 2u);
}
