// gmopt-solve: solve UAI / LG model files with gmopt's solvers and print the result as JSON.
//
//   gmopt-solve MODEL --solver NAME [--iterations N] [--time-limit S] [--labeling-out FILE.MAP]
//   gmopt-solve MODEL --evaluate FILE.MAP
//   gmopt-solve MODEL... --solver NAME --table      one row per model, human-readable
//
// JSON fields: model, solver, energy, lower_bound (null where the solver has none), iterations, time_s (the solver's
// own time, not reading the file) split into setup_s (building its graph, messages or start) and solve_s, status, and labeled for partial solvers; bound_margin and precision_limited (the
// bound's rounding margin, and whether it exceeds 1e-3 of the model's small costs: hard constraints written as huge
// finite costs), and repaired (a +inf labelling made finite). An infinite energy is the string "inf".

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <type_traits>
#include <string>
#include <vector>

#include "gmopt/gmopt.hpp"

namespace {

using Model = gmopt::TableModel<double>;

struct SolveOptions {
  std::optional<std::size_t> iterations;
  double time_limit_s = gmopt::infinity<double>();
  bool general_tables = false;  ///< do not specialise Potts tables
  bool strong = false;          ///< QPBO variants: strong persistencies only
  std::size_t extract_every = 1;  ///< TRW-S: extract a labelling after every N-th iteration (0: only at the end)
};

gmopt::Persistency persistency(const SolveOptions& o) {
  return o.strong ? gmopt::Persistency::strong : gmopt::Persistency::weak;
}

/// What a solver reports back to the tool; `labeled` is set by partial solvers.
struct SolveOutput {
  gmopt::SolverResult<double> result;
  std::optional<std::size_t> labeled;
  std::string pairwise = "table";  ///< the pairwise kind the solver ran on
  double setup_s = 0;              ///< of result.time_s: building the solver's structures (graph, messages, start)
};

/// The setup part of a solver's time, where the solver reports it.
template <class R>
double setup_of(const R& r) {
  if constexpr (std::is_base_of_v<gmopt::QpboResult<double>, R>) return r.time_s - r.solve_time_s;
  else return r.setup_time_s;
}

template <class R>
SolveOutput output(R r, std::string pairwise, std::optional<std::size_t> labeled = std::nullopt) {
  const double setup = setup_of(r);
  return SolveOutput{std::move(r), labeled, std::move(pairwise), setup};
}

template <class Msg>
SolveOutput run_trws(const Model& m, const SolveOptions& o) {
  gmopt::TrwsParams p;
  if (o.iterations) p.max_iterations = *o.iterations;
  p.time_limit_s = o.time_limit_s;
  p.keep_history = false;
  p.extract_every = o.extract_every;
  if (!o.general_tables) {
    if (auto potts = gmopt::as_potts(m)) return output(gmopt::trws<Msg>(*potts, p), "potts");
  }
  return output(gmopt::trws<Msg>(m, p), "table");
}

/// Expansion and swap on the Potts form when every table is Potts-shaped (cheaper terms), else on the tables.
template <bool kExpansion>
SolveOutput run_moves(const Model& m, const SolveOptions& o) {
  gmopt::MoveParams p;
  if (o.iterations) p.max_cycles = *o.iterations;
  p.time_limit_s = o.time_limit_s;
  auto solve = [&](const auto& model) {
    return kExpansion ? gmopt::alpha_expansion(model, p) : gmopt::alpha_beta_swap(model, p);
  };
  if (!o.general_tables) {
    if (auto potts = gmopt::as_potts(m)) return output(solve(*potts), "potts");
  }
  return output(solve(m), "table");
}

using SolverFn = std::function<SolveOutput(const Model&, const SolveOptions&)>;

const std::map<std::string, SolverFn>& solvers() {
  static const std::map<std::string, SolverFn> table = {
      {"icm",
       [](const Model& m, const SolveOptions& o) {
         gmopt::IcmParams p;
         if (o.iterations) p.max_iterations = *o.iterations;
         p.time_limit_s = o.time_limit_s;
         return SolveOutput{gmopt::icm(m, p), std::nullopt};
       }},
      {"trws", run_trws<double>},
      {"trws-float", run_trws<float>},
      {"qpbo",
       [](const Model& m, const SolveOptions& o) {
         gmopt::QpboParams p;
         p.persistency = persistency(o);
         auto r = gmopt::qpbo(m, p);
         const std::size_t labeled = r.labeled;
         return output(std::move(r), "table", labeled);
       }},
      {"qpbo-i",
       [](const Model& m, const SolveOptions& o) {
         gmopt::QpboParams p;
         p.persistency = persistency(o);
         p.improve_rounds = o.iterations.value_or(10);
         p.time_limit_s = o.time_limit_s;
         auto r = gmopt::qpbo(m, p);
         const std::size_t labeled = r.labeled;
         return output(std::move(r), "table", labeled);
       }},
      {"qpbo-p",
       [](const Model& m, const SolveOptions& o) {
         gmopt::QpboParams p;
         p.persistency = persistency(o);
         p.probe = true;
         if (std::isfinite(o.time_limit_s)) p.probe_time_limit_s = o.time_limit_s;
         auto r = gmopt::qpbo(m, p);
         const std::size_t labeled = r.labeled;
         return output(std::move(r), "table", labeled);
       }},
      {"expansion", run_moves<true>},
      {"swap", run_moves<false>},
      {"fusion",
       [](const Model& m, const SolveOptions& o) {
         gmopt::FusionParams p;
         if (o.iterations) p.max_rounds = *o.iterations;
         p.time_limit_s = o.time_limit_s;
         return output(gmopt::fusion_moves(m, p), "table");
       }},
      {"exhaustive",
       [](const Model& m, const SolveOptions&) { return SolveOutput{gmopt::exhaustive_search(m), std::nullopt}; }},
  };
  return table;
}

nlohmann::json number_or_inf(double x) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return x;
}

std::string solver_names() {
  std::string s;
  for (const auto& [name, fn] : solvers()) s += (s.empty() ? "" : ", ") + name;
  return s;
}

std::string fmt(double x, int precision = 10) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", precision, x);
  return buf;
}

std::string table_name(const std::string& path) {
  return std::filesystem::path(path).parent_path().filename().string() + "/" + std::filesystem::path(path).filename().string();
}

/// The energy of the reference labelling next to a model file (MODEL.MAP), if there is one.
std::optional<double> reference_energy(const std::string& model_path, const gmopt::UaiFile& file) {
  std::string base = model_path;
  if (base.size() > 3 && base.compare(base.size() - 3, 3, ".gz") == 0) base.resize(base.size() - 3);
  const std::string map = base + ".MAP";
  if (!std::filesystem::exists(map)) return std::nullopt;
  return gmopt::uai_energy(file, gmopt::read_map_labeling(map));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Solve pairwise graphical models in the UAI format (MARKOV, or .LG log domain) with gmopt."};
  std::vector<std::string> models;
  std::string solver = "icm";
  std::string labeling_out, evaluate, evidence, domain_name = "auto";
  SolveOptions options;
  bool table = false;
  app.add_option("models", models, "model files (.uai, .LG, optionally .gz)")->required()->check(CLI::ExistingFile);
  app.add_option("--solver", solver, "solver: " + solver_names());
  app.add_option("--iterations", options.iterations, "iteration limit (solver-specific meaning)");
  app.add_option("--time-limit", options.time_limit_s, "time limit in seconds");
  app.add_option("--labeling-out", labeling_out, "write the labelling in the UAI .MAP format");
  app.add_option("--evaluate", evaluate, "print the energy of the labelling in this .MAP file instead of solving")
      ->check(CLI::ExistingFile);
  app.add_option("--evidence", evidence, "UAI evidence file clamping variables")->check(CLI::ExistingFile);
  app.add_option("--domain", domain_name, "table domain: auto (.LG in the name means log), probability, log")
      ->check(CLI::IsMember({"auto", "probability", "log"}));
  app.add_flag("--general", options.general_tables, "solve Potts tables as general tables (no O(L) messages)");
  app.add_option("--extract-every", options.extract_every,
                 "TRW-S: extract a labelling after every N-th iteration, 0 only after the last (default 1)");
  app.add_flag("--strong", options.strong,
               "QPBO variants: label only strong persistencies (every optimum agrees), not weak ones (some optimum)");
  app.add_flag("--table", table, "print one human-readable row per model instead of JSON");
  CLI11_PARSE(app, argc, argv);

  const gmopt::UaiDomain domain = domain_name == "log"           ? gmopt::UaiDomain::log
                                  : domain_name == "probability" ? gmopt::UaiDomain::probability
                                                                 : gmopt::UaiDomain::automatic;
  auto it = solvers().find(solver);
  if (evaluate.empty() && it == solvers().end()) {
    std::cerr << "gmopt-solve: unknown solver '" << solver << "' (available: " << solver_names() << ")\n";
    return 2;
  }
  if (models.size() > 1 && (!labeling_out.empty() || !evaluate.empty() || !evidence.empty())) {
    std::cerr << "gmopt-solve: --labeling-out, --evaluate and --evidence take a single model\n";
    return 2;
  }

  try {
    if (table) {
      std::printf("%-42s %8s %4s %8s  %-10s %16s %16s %16s %9s  %s\n", "instance", "nodes", "L", "edges", "solver",
                  "energy", "lower bound", "reference E", "time [s]", "status");
    }
    for (const std::string& path : models) {
      const gmopt::UaiFile file = gmopt::read_uai_file(path, domain);
      Model model = gmopt::to_table_model(file);
      if (!evidence.empty())
        gmopt::clamp_evidence(model, gmopt::parse_uai_evidence(gmopt::read_text_file(evidence), evidence, file.cardinalities));

      if (!evaluate.empty()) {
        const gmopt::Labeling x = gmopt::read_map_labeling(evaluate);
        nlohmann::json j;
        j["model"] = path;
        j["labeling"] = evaluate;
        // Evaluated from the file's factors one by one (not through the merged model), unless evidence changed it.
        gmopt::validate_labeling(model, x);
        j["energy"] = number_or_inf(evidence.empty() ? gmopt::uai_energy(file, x) : gmopt::energy(model, x));
        std::cout << j.dump() << "\n";
        continue;
      }

      SolveOutput out;
      try {
        out = it->second(model, options);
      } catch (const gmopt::ModelError& e) {
        if (!table) throw;
        // In a table of many models, a model the solver cannot take (QPBO on a multi-label model) is one row.
        std::printf("%-42s %8zu %4u %8zu  %-10s %s\n", table_name(path).c_str(), model.num_nodes(), model.max_labels(),
                    model.num_edges(), solver.c_str(), e.what());
        continue;
      }
      const auto& r = out.result;
      if (!labeling_out.empty()) gmopt::write_map_labeling(labeling_out, r.labeling);
      if (table) {
        const std::optional<double> ref = reference_energy(path, file);
        std::printf("%-42s %8zu %4u %8zu  %-10s %16s %16s %16s %9.3f  %s%s\n", table_name(path).c_str(), model.num_nodes(),
                    model.max_labels(), model.num_edges(), solver.c_str(), fmt(r.energy).c_str(),
                    r.has_lower_bound ? fmt(r.lower_bound).c_str() : "-", ref ? fmt(*ref).c_str() : "-", r.time_s,
                    (std::string(gmopt::to_string(r.status)) + (r.precision_limited ? " (precision limited)" : "")).c_str(),
                    out.labeled ? (", labeled " + std::to_string(*out.labeled)).c_str() : "");
        std::fflush(stdout);
        continue;
      }
      nlohmann::json j;
      j["model"] = path;
      j["solver"] = solver;
      j["energy"] = number_or_inf(r.energy);
      j["lower_bound"] = r.has_lower_bound ? number_or_inf(r.lower_bound) : nlohmann::json(nullptr);
      j["iterations"] = r.iterations;
      j["time_s"] = r.time_s;
      j["setup_s"] = out.setup_s;
      j["solve_s"] = r.time_s - out.setup_s;
      j["status"] = gmopt::to_string(r.status);
      j["bound_margin"] = r.bound_margin;
      j["precision_limited"] = r.precision_limited;
      j["repaired"] = r.repaired;
      j["pairwise"] = out.pairwise;
      if (out.labeled) j["labeled"] = *out.labeled;
      std::cout << j.dump() << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "gmopt-solve: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
