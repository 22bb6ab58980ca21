// gmopt-solve: solve UAI / LG model files with gmopt's solvers and print the result as JSON.
//
//   gmopt-solve MODEL --solver NAME [--iterations N] [--time-limit S] [--labeling-out FILE.MAP]
//   gmopt-solve MODEL --evaluate FILE.MAP
//   gmopt-solve MODEL... --solver NAME --table      one row per model, human-readable
//   gmopt-solve MODEL... --compare trws,expansion,...  every listed solver that applies, a table per model and an
//                                                      energy-over-time plot (SVG) per model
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
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <type_traits>
#include <string>
#include <vector>

#include "energy_plot.hpp"
#include "gmopt/gmopt.hpp"

namespace {

using Model = gmopt::TableModel<double>;

struct SolveOptions {
  std::optional<std::size_t> iterations;
  double time_limit_s = gmopt::infinity<double>();
  bool general_tables = false;  ///< do not specialise Potts tables
  bool strong = false;          ///< QPBO variants: strong persistencies only
  /// TRW-S: extract a labelling after every N-th iteration (0: only after the last, which always gives one). 10:
  /// an extraction costs a tenth to a third of an iteration, so extracting after every one made the command 10 to
  /// 33 % slower than the library called with extraction at the end, as Kolmogorov's code computes its energy only
  /// when it prints; every 10th keeps that under 4 % and still shows the energy's course.
  std::size_t extract_every = 10;
  bool history = false;         ///< record the energy (and bound) over time, for --compare's plot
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
  std::vector<gmopt_tools::TracePoint> trace;  ///< energy and bound over time (the final point at least)
};

template <class R, class = void>
struct HasHistory : std::false_type {};
template <class R>
struct HasHistory<R, std::void_t<decltype(std::declval<const R&>().history)>> : std::true_type {};
template <class R, class = void>
struct HasSetupTime : std::false_type {};
template <class R>
struct HasSetupTime<R, std::void_t<decltype(std::declval<const R&>().setup_time_s)>> : std::true_type {};

/// The setup part of a solver's time, where the solver reports it.
template <class R>
double setup_of(const R& r) {
  if constexpr (std::is_base_of_v<gmopt::QpboResult<double>, R>) return r.time_s - r.solve_time_s;
  else if constexpr (HasSetupTime<R>::value) return r.setup_time_s;
  else return 0.0;
}

/// The solver's energy and bound over time: its history where it keeps one (TRW-S: every iteration's bound, the
/// energy where a labelling was extracted; moves: every cycle), then the result as reported.
template <class R>
std::vector<gmopt_tools::TracePoint> trace_of(const R& r) {
  std::vector<gmopt_tools::TracePoint> t;
  if constexpr (HasHistory<R>::value) {
    for (const auto& h : r.history) {
      if constexpr (std::is_same_v<std::decay_t<decltype(h)>, gmopt::TrwsIteration>)
        t.push_back({h.time_s, h.energy, h.lower_bound});
      else
        t.push_back({h.time_s, h.energy, NAN});
    }
  }
  t.push_back({r.time_s, static_cast<double>(r.energy), r.has_lower_bound ? static_cast<double>(r.lower_bound) : NAN});
  return t;
}

template <class R>
SolveOutput output(R r, std::string pairwise, std::optional<std::size_t> labeled = std::nullopt) {
  const double setup = setup_of(r);
  auto trace = trace_of(r);
  return SolveOutput{std::move(r), labeled, std::move(pairwise), setup, std::move(trace)};
}

template <class Msg>
SolveOutput run_trws(const Model& m, const SolveOptions& o) {
  gmopt::TrwsParams p;
  if (o.iterations) p.max_iterations = *o.iterations;
  p.time_limit_s = o.time_limit_s;
  p.keep_history = o.history;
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

/// QPBO and its variants: `p` already says which; the persistency comes from the options.
SolveOutput run_qpbo(const Model& m, const SolveOptions& o, gmopt::QpboParams p) {
  p.persistency = persistency(o);
  auto r = gmopt::qpbo(m, p);
  const std::size_t labeled = r.labeled;
  return output(std::move(r), "table", labeled);
}

using SolverFn = std::function<SolveOutput(const Model&, const SolveOptions&)>;

const std::map<std::string, SolverFn>& solvers() {
  static const std::map<std::string, SolverFn> table = {
      {"icm",
       [](const Model& m, const SolveOptions& o) {
         gmopt::IcmParams p;
         if (o.iterations) p.max_iterations = *o.iterations;
         p.time_limit_s = o.time_limit_s;
         return output(gmopt::icm(m, p), "table");
       }},
      {"trws", run_trws<double>},
      {"trws-float", run_trws<float>},
      {"qpbo", [](const Model& m, const SolveOptions& o) { return run_qpbo(m, o, {}); }},
      {"qpbo-i",
       [](const Model& m, const SolveOptions& o) {
         gmopt::QpboParams p;
         p.improve_rounds = o.iterations.value_or(10);
         p.time_limit_s = o.time_limit_s;
         return run_qpbo(m, o, p);
       }},
      {"qpbo-p",
       [](const Model& m, const SolveOptions& o) {
         gmopt::QpboParams p;
         p.probe = true;
         if (std::isfinite(o.time_limit_s)) p.probe_time_limit_s = o.time_limit_s;
         return run_qpbo(m, o, p);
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
       [](const Model& m, const SolveOptions&) { return output(gmopt::exhaustive_search(m), "table"); }},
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

/// --compare: each listed solver on the model (a solver that does not apply, such as QPBO on a multi-label model or
/// expansion on a non-metric one, is a row saying why), the table, and the energy-over-time plot.
void compare_on(const std::string& path, const Model& model, const std::vector<std::string>& names, SolveOptions options,
                const std::string& plot_dir) {
  options.history = true;
  struct Row {
    std::string solver, error;
    SolveOutput out;
  };
  std::vector<Row> rows;
  double best_bound = -gmopt::infinity<double>();
  for (const std::string& name : names) {
    Row row{name, {}, {}};
    try {
      row.out = solvers().at(name)(model, options);
      if (row.out.result.has_lower_bound) best_bound = std::max(best_bound, row.out.result.lower_bound);
    } catch (const gmopt::ModelError& e) {
      row.error = e.what();
    }
    rows.push_back(std::move(row));
  }
  std::printf("%s: %zu nodes, up to %u labels, %zu edges\n", path.c_str(), model.num_nodes(), model.max_labels(),
              model.num_edges());
  std::printf("  %-11s %18s %18s %11s %9s %9s %9s  %s\n", "solver", "energy", "lower bound", "gap", "setup [s]",
              "solve [s]", "total [s]", "status");
  std::vector<gmopt_tools::Trace> traces;
  for (const Row& row : rows) {
    if (!row.error.empty()) {
      std::printf("  %-11s does not apply: %s\n", row.solver.c_str(), row.error.c_str());
      continue;
    }
    const auto& r = row.out.result;
    // The gap to the best bound of any solver in the comparison, relative to the energy.
    const double gap = std::isfinite(best_bound) && std::isfinite(r.energy)
                           ? (r.energy - best_bound) / std::max(1.0, std::abs(r.energy)) : NAN;
    std::printf("  %-11s %18s %18s %11s %9.3f %9.3f %9.3f  %s\n", row.solver.c_str(), fmt(r.energy, 12).c_str(),
                r.has_lower_bound ? fmt(r.lower_bound, 12).c_str() : "-",
                std::isnan(gap) ? "-" : fmt(gap, 3).c_str(), row.out.setup_s, r.time_s - row.out.setup_s, r.time_s,
                gmopt::to_string(r.status));
    traces.push_back({row.solver, row.out.trace});
  }
  std::filesystem::create_directories(plot_dir);
  std::string stem = std::filesystem::path(path).filename().string();
  for (const char* ext : {".gz", ".uai", ".LG"})
    if (stem.size() > std::strlen(ext) && stem.compare(stem.size() - std::strlen(ext), std::strlen(ext), ext) == 0)
      stem.resize(stem.size() - std::strlen(ext));
  const std::string plot = (std::filesystem::path(plot_dir) / (stem + ".svg")).string();
  gmopt_tools::write_energy_plot(plot, stem + ": energy over time", traces);
  std::printf("  energy over time: %s\n\n", plot.c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Solve pairwise graphical models in the UAI format (MARKOV, or .LG log domain) with gmopt."};
  std::vector<std::string> models;
  std::string solver = "icm";
  std::string labeling_out, evaluate, evidence, domain_name = "auto";
  SolveOptions options;
  bool table = false;
  std::vector<std::string> compare;
  std::string plot_dir = ".";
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
                 "TRW-S: extract a labelling after every N-th iteration and after the last; 0 only after the last (default "
                 "10: an extraction costs up to a third of an iteration)");
  app.add_flag("--strong", options.strong,
               "QPBO variants: label only strong persistencies (every optimum agrees), not weak ones (some optimum)");
  app.add_flag("--table", table, "print one human-readable row per model instead of JSON");
  app.add_option("--compare", compare,
                 "comma-separated solvers to run on each model: a table (energy, bound, gap to the best bound, setup, "
                 "solve and total time, status) and an energy-over-time plot MODEL.svg in --plot-dir")
      ->delimiter(',');
  app.add_option("--plot-dir", plot_dir, "folder for --compare's plots (default: the current folder)");
  CLI11_PARSE(app, argc, argv);

  const gmopt::UaiDomain domain = domain_name == "log"           ? gmopt::UaiDomain::log
                                  : domain_name == "probability" ? gmopt::UaiDomain::probability
                                                                 : gmopt::UaiDomain::automatic;
  auto it = solvers().find(solver);
  if (evaluate.empty() && it == solvers().end()) {
    std::cerr << "gmopt-solve: unknown solver '" << solver << "' (available: " << solver_names() << ")\n";
    return 2;
  }
  for (const std::string& name : compare)
    if (!solvers().count(name)) {
      std::cerr << "gmopt-solve: unknown solver '" << name << "' in --compare (available: " << solver_names() << ")\n";
      return 2;
    }
  if (!compare.empty() && (table || !evaluate.empty() || !labeling_out.empty())) {
    std::cerr << "gmopt-solve: --compare prints its own table; it does not take --table, --evaluate or --labeling-out\n";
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

      if (!compare.empty()) {
        compare_on(path, model, compare, options, plot_dir);
        continue;
      }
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
