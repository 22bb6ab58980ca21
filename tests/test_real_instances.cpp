// The real MRF instances of ../shared/data/mrf: the reader must reproduce the sizes and the reference energies that
// SOURCES.md lists, and ICM's energies must equal an independent evaluation from the file's own factors.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "gmopt/io/map_file.hpp"
#include "gmopt/io/uai.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/solvers/icm.hpp"

using namespace gmopt;
namespace fs = std::filesystem;

namespace {

const fs::path kMrfDir = fs::path(GMOPT_SHARED_DATA_DIR) / "mrf";

struct SourceRow {
  std::size_t nodes = 0, max_labels = 0, edges = 0;
  std::optional<double> reference_energy;
};

/// Rows of the SOURCES.md table: "| dir/file (bytes) | n / K / edges ... | ... | refE |".
std::map<std::string, SourceRow> read_sources() {
  std::ifstream in(kMrfDir / "SOURCES.md");
  std::map<std::string, SourceRow> rows;
  std::string line;
  const std::regex file_re(R"(^\| ([A-Za-z0-9_.\-]+/[A-Za-z0-9_.\-]+) \(\d+[^)]*\)[^|]*\| (\d+) / (\d+) / (\d+))");
  while (std::getline(in, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, file_re)) continue;
    SourceRow r;
    r.nodes = std::stoul(m[2]);
    r.max_labels = std::stoul(m[3]);
    r.edges = std::stoul(m[4]);
    // Last cell: the reference energy, written with a Unicode minus (U+2212) where negative, or a dash.
    std::string last = line.substr(0, line.find_last_of('|'));
    last = last.substr(last.find_last_of('|') + 1);
    const std::string minus = "\xE2\x88\x92";
    bool negative = false;
    if (auto p = last.find(minus); p != std::string::npos) {
      negative = true;
      last.replace(p, minus.size(), "");
    }
    std::istringstream num(last);
    double v = 0;
    if (num >> v) r.reference_energy = negative ? -v : v;
    rows[m[1]] = r;
  }
  return rows;
}

std::vector<std::string> instances() {
  std::vector<std::string> out;
  for (const char* dir : {"uai2014-MAP", "uai2014-MAR", "uai2012-MPE", "toulbar2", "converted"}) {
    for (const auto& e : fs::directory_iterator(kMrfDir / dir)) {
      const std::string name = e.path().filename().string();
      if (name.find(".MAP") != std::string::npos || name.find(".evid") != std::string::npos) continue;
      out.push_back(std::string(dir) + "/" + name);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::optional<fs::path> map_file_of(const std::string& rel) {
  fs::path p = kMrfDir / (rel + ".MAP");
  if (fs::exists(p)) return p;
  return std::nullopt;
}

double rel_err(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }

std::string run(const std::string& cmd) {
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  if (!pipe) return "";
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe.get()) != nullptr) out += buf.data();
  return out;
}

}  // namespace

TEST(RealInstances, SourcesTableIsReadAndEveryInstanceIsListed) {
  ASSERT_TRUE(fs::exists(kMrfDir / "SOURCES.md")) << "shared data not found at " << kMrfDir
                                                   << " (set GMOPT_SHARED_DATA_DIR)";
  const auto rows = read_sources();
  const auto files = instances();
  EXPECT_GE(files.size(), 20u);
  std::size_t with_reference = 0;
  for (const auto& f : files) {
    ASSERT_TRUE(rows.count(f)) << f << " is not in SOURCES.md";
    if (rows.at(f).reference_energy) ++with_reference;
  }
  EXPECT_EQ(with_reference, 13u);
}

class RealInstance : public ::testing::TestWithParam<std::string> {};

TEST_P(RealInstance, SizesReferenceEnergyAndIcmAgreeWithTheFile) {
  const std::string rel = GetParam();
  const SourceRow row = read_sources().at(rel);
  const UaiFile file = read_uai_file((kMrfDir / rel).string());
  const TableModel<double> m = to_table_model(file);
  EXPECT_EQ(m.num_nodes(), row.nodes);
  EXPECT_EQ(m.max_labels(), row.max_labels);
  EXPECT_EQ(m.num_edges(), row.edges);

  if (const auto map = map_file_of(rel)) {
    const Labeling x = read_map_labeling(map->string());
    ASSERT_TRUE(row.reference_energy.has_value()) << rel << " has a .MAP but no refE";
    const double e = energy(m, x);
    EXPECT_LT(rel_err(e, *row.reference_energy), 1e-6) << rel << ": " << e << " vs " << *row.reference_energy;
    EXPECT_LT(rel_err(e, uai_energy(file, x)), 1e-12);
  }

  const auto r = icm(m);
  EXPECT_EQ(r.status, SolverStatus::converged) << rel;
  EXPECT_TRUE(std::isfinite(r.energy)) << rel;
  EXPECT_EQ(r.energy, energy(m, r.labeling));
  EXPECT_LT(rel_err(r.energy, uai_energy(file, r.labeling)), 1e-9) << rel;
}

INSTANTIATE_TEST_SUITE_P(SharedMrf, RealInstance, ::testing::ValuesIn(instances()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string s = info.param;
                           for (char& c : s)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return s;
                         });

// The command-line solver: the energy it prints equals an independent evaluation (from the file's own factors) of
// the labelling it writes.
class RealInstanceCli : public ::testing::TestWithParam<std::string> {};

TEST_P(RealInstanceCli, IcmEnergyEqualsEvaluationOfWrittenLabelling) {
  const std::string rel = GetParam();
  std::string stem = rel;
  for (char& c : stem)
    if (c == '/') c = '_';
  const fs::path tmp = fs::temp_directory_path() / ("gmopt_cli_" + stem + ".MAP");
  const std::string model = (kMrfDir / rel).string();
  const std::string solved =
      run(std::string(GMOPT_SOLVE_EXE) + " '" + model + "' --solver icm --labeling-out '" + tmp.string() + "'");
  const auto j = nlohmann::json::parse(solved, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << rel << ": " << solved;
  EXPECT_EQ(j["solver"], "icm");
  EXPECT_TRUE(j["lower_bound"].is_null());
  EXPECT_TRUE(j["iterations"].is_number_integer());
  EXPECT_GE(j["time_s"].get<double>(), 0.0);
  EXPECT_EQ(j["status"], "converged");
  const std::string evaluated = run(std::string(GMOPT_SOLVE_EXE) + " '" + model + "' --evaluate '" + tmp.string() + "'");
  const auto k = nlohmann::json::parse(evaluated, nullptr, false);
  ASSERT_FALSE(k.is_discarded()) << rel << ": " << evaluated;
  ASSERT_TRUE(j["energy"].is_number() && k["energy"].is_number()) << solved << evaluated;
  EXPECT_LT(rel_err(j["energy"].get<double>(), k["energy"].get<double>()), 1e-9) << rel;
  fs::remove(tmp);
}

INSTANTIATE_TEST_SUITE_P(SharedMrf, RealInstanceCli, ::testing::ValuesIn(instances()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string s = info.param;
                           for (char& c : s)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return s;
                         });

TEST(GmoptSolveCli, ErrorsNameTheFileAndLineAndExitNonZero) {
  const std::string exe = GMOPT_SOLVE_EXE;
  const std::string broken = std::string(GMOPT_TEST_DATA_DIR) + "/broken_uai/arity_three.uai";
  EXPECT_NE(std::system((exe + " " + broken + " >/dev/null 2>&1").c_str()), 0);
  const std::string err = run(exe + " " + broken + " 2>&1");
  EXPECT_NE(err.find("arity_three.uai:5: factor 0 has arity 3"), std::string::npos) << err;
  const std::string unknown = run(exe + " " + broken + " --solver nosuch 2>&1");
  EXPECT_NE(unknown.find("unknown solver 'nosuch'"), std::string::npos) << unknown;
}

// QPBO from the command line: weak persistencies by default, --strong for those every optimum agrees with. On a
// model with ties (every node's two labels cost the same) the roof dual leaves every node free: weak persistency
// labels them all (any labelling is optimal), strong persistency none.
TEST(GmoptSolveCli, QpboLabelsWeakPersistenciesUnlessAskedForStrongOnes) {
  const fs::path model = fs::temp_directory_path() / "gmopt_ties.uai";
  {
    std::ofstream out(model);
    out << "MARKOV\n3\n2 2 2\n2\n2 0 1\n2 1 2\n\n4\n1 1 1 1\n\n4\n1 1 1 1\n";
  }
  const std::string exe = GMOPT_SOLVE_EXE;
  const std::string weak = run(exe + " '" + model.string() + "' --solver qpbo --table");
  const std::string strong = run(exe + " '" + model.string() + "' --solver qpbo --strong --table");
  EXPECT_NE(weak.find("labeled 3"), std::string::npos) << weak;
  EXPECT_NE(strong.find("labeled 0"), std::string::npos) << strong;
}

// --compare: every listed solver on the model, a row each (one that does not apply says why), and the plot. On a
// small Potts chain every solver that applies reaches the exhaustive optimum, and the plot draws one result per
// solver that ran.
TEST(GmoptSolveCli, CompareRunsEverySolverThatAppliesAndPlotsTheirEnergies) {
  const fs::path dir = fs::temp_directory_path() / "gmopt_compare_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path model = dir / "chain.uai";
  {
    std::ofstream out(model);  // 4 nodes, 3 labels, a chain with Potts edges (log domain not needed: MARKOV tables)
    out << "MARKOV\n4\n3 3 3 3\n7\n1 0\n1 1\n1 2\n1 3\n2 0 1\n2 1 2\n2 2 3\n\n"
        << "3\n0.2 0.5 0.3\n\n3\n0.6 0.1 0.3\n\n3\n0.1 0.1 0.8\n\n3\n0.3 0.4 0.3\n\n";
    for (int e = 0; e < 3; ++e) out << "9\n1 0.4 0.4\n0.4 1 0.4\n0.4 0.4 1\n\n";
  }
  const std::string exe = GMOPT_SOLVE_EXE;
  const std::string out = run(exe + " '" + model.string() + "' --compare trws,expansion,qpbo,exhaustive --plot-dir '" +
                              (dir / "plots").string() + "' 2>&1");
  EXPECT_NE(out.find("qpbo        does not apply"), std::string::npos) << out;
  auto energy_of = [&](const std::string& solver) {
    const std::size_t at = out.find("\n  " + solver + " ");
    if (at == std::string::npos) return std::nan("");
    return std::strtod(out.c_str() + at + 3 + solver.size(), nullptr);
  };
  const double optimum = energy_of("exhaustive");
  ASSERT_TRUE(std::isfinite(optimum)) << out;
  EXPECT_NEAR(energy_of("trws"), optimum, 1e-9) << out;
  EXPECT_NEAR(energy_of("expansion"), optimum, 1e-9) << out;

  std::ifstream svg(dir / "plots" / "chain.svg");
  ASSERT_TRUE(svg.good()) << out;
  const std::string text((std::istreambuf_iterator<char>(svg)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.rfind("<svg", 0), 0u);
  std::size_t results = 0;
  for (std::size_t p = text.find("class=\"result\""); p != std::string::npos; p = text.find("class=\"result\"", p + 1)) ++results;
  EXPECT_EQ(results, 3u) << "one dot per solver that ran (trws, expansion, exhaustive)";
  EXPECT_NE(text.find(">trws"), std::string::npos);
  EXPECT_EQ(text.find(">qpbo"), std::string::npos) << "a solver that did not apply has no line";
  EXPECT_NE(text.find("class=\"bound\""), std::string::npos) << "TRW-S's bound is drawn";

  const std::string bad = run(exe + " '" + model.string() + "' --compare trws,nosuch 2>&1");
  EXPECT_NE(bad.find("unknown solver 'nosuch' in --compare"), std::string::npos) << bad;
  fs::remove_all(dir);
}
