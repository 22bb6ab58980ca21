#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <unistd.h>

#include "gmopt/io/map_file.hpp"
#include "gmopt/io/uai.hpp"
#include "gmopt/model/energy.hpp"
#include "support/random_models.hpp"

using namespace gmopt;

namespace {
/// A folder of this test's own in the temp dir, removed with the guard (so that test runs leave nothing behind).
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("gmopt_test_io_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};
}  // namespace

TEST(Uai, FirstScopeVariableIsTheMostSignificantDigit) {
  // Variables: 0 with 2 labels, 1 with 3 labels. Scope "2 1 0": rows are labels of variable 1.
  const std::string text =
      "MARKOV\n2\n2 3\n3\n1 0\n2 1 0\n0\n"
      "2\n 0.5 0.25\n"
      "6\n 1 2\n 3 4\n 5 6\n"
      "1\n 7\n";
  const UaiFile f = parse_uai(text, "inline.uai");
  const TableModel<double> m = to_table_model(f);
  ASSERT_EQ(m.num_edges(), 1u);
  // x0 = 1, x1 = 2: unary -ln 0.25, pair table entry [x1=2][x0=1] = 6, constant -ln 7.
  const double expected = -std::log(0.25) - std::log(6.0) - std::log(7.0);
  EXPECT_NEAR(energy(m, {1, 2}), expected, 1e-12);
  EXPECT_NEAR(uai_energy(f, {1, 2}), expected, 1e-12);
  EXPECT_NEAR(m.pairwise(0, 1, 2), -std::log(6.0), 1e-12);  // edge stored as (0, 1): row = label of 0
}

TEST(Uai, ZeroPotentialIsInfinityAndLogDomainNegates) {
  const std::string text = "MARKOV\n2\n2 2\n1\n2 0 1\n4\n1 0 0.5 2\n";
  const auto m = to_table_model(parse_uai(text, "z.uai"));
  EXPECT_TRUE(is_plus_infinity(energy(m, {0, 1})));
  EXPECT_NEAR(energy(m, {1, 1}), -std::log(2.0), 1e-15);
  const std::string lg = "MARKOV\n2\n2 2\n1\n2 0 1\n4\n1 -inf 0.5 -765\n";
  const auto l = to_table_model(parse_uai(lg, "z.LG"));
  EXPECT_TRUE(is_plus_infinity(energy(l, {0, 1})));
  EXPECT_EQ(energy(l, {1, 1}), 765);
  EXPECT_EQ(energy(l, {0, 0}), -1);
  // The name decides under automatic; an explicit domain overrides it.
  EXPECT_EQ(energy(to_table_model(parse_uai(lg, "z.uai", UaiDomain::log)), {1, 1}), 765);
  EXPECT_EQ(uai_domain_for("dir.LG/x.uai"), UaiDomain::probability);
  EXPECT_EQ(uai_domain_for("dir/x.LG.gz"), UaiDomain::log);
}

TEST(Uai, OneLabelVariablesRepeatsAndBayesAreRead) {
  const std::string text = "BAYES\n3\n1 2 2\n4\n1 0\n2 1 2\n2 2 1\n1 2\n1\n3\n4\n1 2 3 4\n4\n1 1 1 1\n2\n1 0.5\n";
  const UaiFile f = parse_uai(text, "b.uai");
  EXPECT_EQ(f.network_type, "BAYES");
  const auto m = to_table_model(f);
  EXPECT_EQ(m.num_edges(), 1u);
  EXPECT_NEAR(energy(m, {0, 1, 1}), -std::log(3.0) - std::log(4.0) - std::log(0.5), 1e-12);
}

TEST(Uai, WriteReadRoundTripInBothDomainsAndGzip) {
  std::mt19937 rng(4);
  const TempDir temp;
  const auto& dir = temp.path();
  for (int trial = 0; trial < 12; ++trial) {
    test::RandomModelSpec spec;
    spec.shape = static_cast<test::Shape>(trial % 6);
    spec.nodes = 5 + trial;
    spec.max_labels = 4;
    spec.infinite_fraction = 0.1;
    const auto m = test::random_model(spec, rng);
    for (const char* name : {"m.uai", "m.LG", "m.uai.gz", "m.LG.gz"}) {
      const std::string path = (dir / name).string();
      write_uai(path, m);
      const auto back = read_uai(path);
      ASSERT_EQ(back.num_nodes(), m.num_nodes());
      ASSERT_EQ(back.num_edges(), m.num_edges());
      for (int i = 0; i < 20; ++i) {
        Labeling x(m.num_nodes());
        for (std::size_t u = 0; u < x.size(); ++u)
          x[u] = std::uniform_int_distribution<Label>(0, m.num_labels(static_cast<NodeId>(u)) - 1)(rng);
        const double a = energy(m, x), b = energy(back, x);
        if (is_plus_infinity(a)) {
          EXPECT_TRUE(is_plus_infinity(b)) << name;
        } else {
          EXPECT_NEAR(a, b, 1e-9 * (1 + std::abs(a))) << name;
        }
      }
    }
  }
}

TEST(Uai, EvidenceInBothFormatsClampsVariables) {
  const std::vector<Label> card{2, 3, 2};
  const auto a = parse_uai_evidence("2 1 2 0 1", "new.evid", card);
  const auto b = parse_uai_evidence("1\n2 1 2 0 1\n", "old.evid", card);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a[0], (std::pair<NodeId, Label>{1, 2}));
  EXPECT_TRUE(parse_uai_evidence("0", "none.evid", card).empty());
  EXPECT_THROW(parse_uai_evidence("1 1 3", "bad.evid", card), ParseError);
  EXPECT_THROW(parse_uai_evidence("1 5 0", "bad.evid", card), ParseError);
  EXPECT_THROW(parse_uai_evidence("2 1 2 0", "bad.evid", card), ParseError);
  auto m = to_table_model(parse_uai("MARKOV\n3\n2 3 2\n0\n", "e.uai"));
  clamp_evidence(m, a);
  EXPECT_EQ(energy(m, {1, 2, 0}), 0);
  EXPECT_TRUE(is_plus_infinity(energy(m, {1, 1, 0})));
}

TEST(MapFile, RoundTripAndErrors) {
  const Labeling x{0, 3, 1, 2};
  EXPECT_EQ(parse_map_labeling(format_map_labeling(x), "x.MAP"), x);
  EXPECT_EQ(parse_map_labeling("4 0 3 1 2\n", "x.MAP"), x);
  EXPECT_EQ(parse_map_labeling("MPE\n4 0 3 1 2\n", "x.MAP"), x);
  EXPECT_THROW(parse_map_labeling("MAP\n4 0 3 1\n", "x.MAP"), ParseError);
  EXPECT_THROW(parse_map_labeling("MAP\n2 0 3 1\n", "x.MAP"), ParseError);
  EXPECT_THROW(parse_map_labeling("MAP\n2 0 -1\n", "x.MAP"), ParseError);
  const TempDir temp;
  EXPECT_THROW(read_map_labeling((temp.path() / "missing.MAP").string()), ParseError);
}

TEST(FileText, AFolderIsRejectedNamingIt) {
  // A folder opens as a stream on Linux; its "size" must not be trusted, and reading it must say what it is.
  const TempDir temp;
  const std::string dir = temp.path().string();
  try {
    read_uai(dir);
    FAIL() << "a folder was read as a model";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find(dir), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

// Every file in the broken corpus is rejected with a ParseError naming the file, a line where it applies, and the
// expected problem (the corpus' EXPECTED file pairs each name with a phrase of its message).
TEST(Uai, BrokenCorpusIsRejectedWithClearMessages) {
  const std::filesystem::path dir = GMOPT_TEST_DATA_DIR "/broken_uai";
  std::ifstream manifest(dir / "EXPECTED");
  ASSERT_TRUE(manifest) << "missing " << (dir / "EXPECTED");
  std::string line;
  std::size_t checked = 0;
  while (std::getline(manifest, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto bar = line.find(" | ");
    ASSERT_NE(bar, std::string::npos) << line;
    const std::string file = line.substr(0, bar), phrase = line.substr(bar + 3);
    const std::string path = (dir / file).string();
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    try {
      const auto m = read_uai(path);
      ADD_FAILURE() << file << " was accepted";
    } catch (const ParseError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(file), std::string::npos) << msg;
      EXPECT_NE(msg.find(phrase), std::string::npos) << file << ": '" << msg << "' lacks '" << phrase << "'";
    }
    ++checked;
  }
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.path().filename() != "EXPECTED") ++files;
  EXPECT_EQ(checked, files) << "every corpus file needs an EXPECTED line";
  EXPECT_GE(checked, 20u);
}
