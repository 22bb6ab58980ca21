#pragma once
// The UAI inference-competition model format (MARKOV or BAYES), for pairwise models, and its log-domain variant.
//
//   MARKOV                 header (BAYES is read the same way: MAP of a Bayes net is MAP of its factors)
//   n                      number of variables
//   k_0 ... k_{n-1}        labels per variable (k >= 1)
//   m                      number of factors
//   a v_1 .. v_a           m scopes; arity a in {0, 1, 2} (gmopt reads pairwise models), any variable order
//   e t_1 .. t_e           m tables, in scope order; e = product of the scope's label counts. The FIRST variable
//                          of the scope is the most significant digit (the last varies fastest).
//
// Domains (UaiDomain):
//   probability  entries are potentials phi >= 0, energy = -ln(phi); phi = 0 is energy +inf.
//   log          toulbar2's `.LG` convention: entries are ln(phi), energy = -entry; "-inf" is energy +inf.
//                Needed where potentials under- or overflow a double (e.g. stereo unaries of several hundred).
//   automatic    log if the file name contains ".LG" (as toulbar2 decides), else probability.
// Factors on the same scope add up, unary factors may be missing, and arity-0 factors become the model's constant.
// gzip-compressed files are read transparently.
//
// Evidence (.evid) files clamp variables: "k v_1 x_1 ... v_k x_k" (UAI 2012 and later) or the older
// "1 k v_1 x_1 ..." with a leading sample count of 1. Clamping sets every other label of v_i to +inf.
//
// Every malformed file throws ParseError "FILE:LINE: what was expected".

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "gmopt/core/error.hpp"
#include "gmopt/core/types.hpp"
#include "gmopt/detail/text_scanner.hpp"
#include "gmopt/io/file_text.hpp"
#include "gmopt/model/energy.hpp"
#include "gmopt/model/table_model.hpp"

namespace gmopt {

enum class UaiDomain { automatic, probability, log };

/// Upper bound on the sum of all label counts of a model read from a file (guards against corrupt counts).
inline constexpr std::uint64_t kMaxTotalLabels = std::uint64_t{1} << 28;

/// One factor as it stands in the file; its table, converted to energies, is in the file's table pool.
struct UaiFactor {
  std::vector<NodeId> scope;  ///< in file order (not sorted)
  std::uint32_t table = 0;    ///< id in UaiFile::tables; first scope variable most significant
  std::size_t line = 0;       ///< line of the scope in the file
};

/// A UAI file as written: variables and factors, before repeated factors are merged. Identical tables are stored
/// once (a stereo model's hundred thousand equal Potts tables take the memory of one).
struct UaiFile {
  std::string name;
  std::string network_type;  ///< "MARKOV" or "BAYES"
  UaiDomain domain = UaiDomain::probability;
  std::vector<Label> cardinalities;
  std::vector<UaiFactor> factors;
  detail::TablePool<double> tables;

  /// The energies of factor f's table (the product of its scope's label counts of them).
  const double* energies(const UaiFactor& f) const { return tables.view(f.table).data; }
  std::size_t table_size(const UaiFactor& f) const {
    const TableView<double> t = tables.view(f.table);
    return static_cast<std::size_t>(t.rows) * t.cols;
  }
};

/// The domain a file name implies under UaiDomain::automatic.
inline UaiDomain uai_domain_for(const std::string& file_name, UaiDomain requested = UaiDomain::automatic) {
  if (requested != UaiDomain::automatic) return requested;
  const std::size_t slash = file_name.find_last_of('/');
  const std::string base = slash == std::string::npos ? file_name : file_name.substr(slash + 1);
  return base.find(".LG") != std::string::npos ? UaiDomain::log : UaiDomain::probability;
}

/// Parses UAI text. `name` is used in error messages and, under automatic, to choose the domain.
inline UaiFile parse_uai(std::string_view text, const std::string& name, UaiDomain domain = UaiDomain::automatic) {
  detail::TextScanner in(text, name);
  UaiFile f;
  f.name = name;
  f.domain = uai_domain_for(name, domain);
  const std::string_view type = in.expect("the network type MARKOV or BAYES");
  if (type != "MARKOV" && type != "BAYES") in.fail("expected the network type MARKOV or BAYES, got '" + std::string(type.substr(0, 40)) + "'");
  f.network_type = std::string(type);

  // Every count is bounded by what the rest of the text could hold (each item needs >= 2 bytes), so a corrupt count
  // cannot make us allocate gigabytes.
  const std::uint64_t n = in.expect_uint("the number of variables", std::min<std::uint64_t>(in.remaining_bytes() / 2 + 1, kInvalidNode - 1));
  f.cardinalities.resize(n);
  std::uint64_t total_labels = 0;
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::uint64_t k = in.expect_uint([&] { return "the label count of variable " + std::to_string(i); }, kInvalidLabel - 1);
    if (k == 0) in.fail("variable " + std::to_string(i) + " has 0 labels (needs at least 1)");
    f.cardinalities[i] = static_cast<Label>(k);
    total_labels += k;
    if (total_labels > kMaxTotalLabels)
      in.fail("the label counts add up to more than " + std::to_string(kMaxTotalLabels) +
              ", gmopt's limit for one model (corrupt label count?)");
  }
  const std::uint64_t m = in.expect_uint("the number of factors", in.remaining_bytes() / 2 + 1);
  f.factors.resize(m);
  for (std::uint64_t j = 0; j < m; ++j) {
    UaiFactor& fac = f.factors[j];
    const std::uint64_t arity = in.expect_uint([&] { return "the arity of factor " + std::to_string(j); });
    fac.line = in.line();
    if (arity > 2)
      in.fail("factor " + std::to_string(j) + " has arity " + std::to_string(arity) +
              "; gmopt reads pairwise models (arity 0, 1 or 2)");
    for (std::uint64_t a = 0; a < arity; ++a) {
      const std::uint64_t v = in.expect_uint([&] { return "variable " + std::to_string(a) + " of factor " + std::to_string(j); });
      if (v >= n)
        in.fail("factor " + std::to_string(j) + " refers to variable " + std::to_string(v) + ", but there are " +
                std::to_string(n) + " variables");
      fac.scope.push_back(static_cast<NodeId>(v));
    }
    if (arity == 2 && fac.scope[0] == fac.scope[1])
      in.fail("factor " + std::to_string(j) + " has variable " + std::to_string(fac.scope[0]) + " twice in its scope");
  }
  std::vector<double> entries;
  for (std::uint64_t j = 0; j < m; ++j) {
    UaiFactor& fac = f.factors[j];
    std::uint64_t expected = 1;
    for (NodeId v : fac.scope) expected *= f.cardinalities[v];
    const std::uint64_t e = in.expect_uint([&] { return "the entry count of factor " + std::to_string(j) + "'s table"; });
    if (e != expected)
      in.fail("factor " + std::to_string(j) + " (scope on line " + std::to_string(fac.line) + ") needs " +
              std::to_string(expected) + " table entries, the file says " + std::to_string(e));
    if (e > in.remaining_bytes()) in.fail("factor " + std::to_string(j) + "'s table is cut short by the end of the file");
    entries.resize(e);
    for (std::uint64_t i = 0; i < e; ++i) {
      const double x =
          in.expect_double([&] { return "entry " + std::to_string(i) + " of factor " + std::to_string(j) + "'s table"; });
      double energy;
      if (f.domain == UaiDomain::probability) {
        if (x < 0)
          in.fail("entry " + std::to_string(i) + " of factor " + std::to_string(j) + " is " + std::to_string(x) +
                  ": a potential must be >= 0");
        if (std::isinf(x))
          in.fail("entry " + std::to_string(i) + " of factor " + std::to_string(j) + " is an infinite potential");
        energy = x == 0 ? infinity<double>() : -std::log(x);
      } else {
        if (x == infinity<double>())
          in.fail("entry " + std::to_string(i) + " of factor " + std::to_string(j) +
                  " is +inf: in the log domain that is energy -inf");
        energy = -x;
      }
      entries[i] = energy;
    }
    const Label rows = fac.scope.size() == 2 ? f.cardinalities[fac.scope[0]] : 1;
    fac.table = f.tables.intern(entries.data(), rows, static_cast<Label>(e / rows));
  }
  if (!in.at_end()) {
    (void)in.next();
    in.fail("unexpected text after the last factor table");
  }
  return f;
}

/// Reads a UAI file from disk (gzip or plain).
inline UaiFile read_uai_file(const std::string& path, UaiDomain domain = UaiDomain::automatic) {
  return parse_uai(read_text_file(path), path, domain);
}

/// Energy of x computed straight from the file's factors, one by one: an evaluation independent of TableModel.
inline double uai_energy(const UaiFile& f, const Labeling& x) {
  if (x.size() != f.cardinalities.size())
    throw ModelError("labeling has " + std::to_string(x.size()) + " labels, " + f.name + " has " +
                     std::to_string(f.cardinalities.size()) + " variables");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (x[i] >= f.cardinalities[i])
      throw ModelError("label " + std::to_string(x[i]) + " of variable " + std::to_string(i) + " is out of range");
  long double sum = 0;
  for (const UaiFactor& fac : f.factors) {
    std::size_t index = 0;
    for (NodeId v : fac.scope) index = index * f.cardinalities[v] + x[v];
    sum += f.energies(fac)[index];
  }
  return static_cast<double>(sum);
}

/// Parses an evidence file for a model with the given label counts: the (variable, label) pairs to clamp.
inline std::vector<std::pair<NodeId, Label>> parse_uai_evidence(std::string_view text, const std::string& name,
                                                                const std::vector<Label>& cardinalities) {
  // Count tokens first: "k pairs" has 1 + 2k tokens, "1 k pairs" (a sample count first) has 2 + 2k.
  std::size_t tokens = 0;
  {
    detail::TextScanner count(text, name);
    while (!count.next().empty()) ++tokens;
  }
  detail::TextScanner in(text, name);
  std::vector<std::pair<NodeId, Label>> out;
  if (tokens == 0) return out;
  std::uint64_t k = in.expect_uint("the number of evidence variables");
  if (tokens != 1 + 2 * k) {
    // Older format: the first number counts samples.
    if (k != 1) in.fail("evidence with " + std::to_string(k) + " samples; gmopt reads exactly one");
    k = in.expect_uint("the number of evidence variables");
    if (tokens != 2 + 2 * k)
      in.fail("evidence lists " + std::to_string(k) + " variables but holds " + std::to_string(tokens) + " numbers");
  }
  for (std::uint64_t i = 0; i < k; ++i) {
    const std::uint64_t v = in.expect_uint("an evidence variable");
    if (v >= cardinalities.size())
      in.fail("evidence variable " + std::to_string(v) + " does not exist (the model has " +
              std::to_string(cardinalities.size()) + ")");
    const std::uint64_t l = in.expect_uint([&] { return "the label of evidence variable " + std::to_string(v); });
    if (l >= cardinalities[v])
      in.fail("evidence label " + std::to_string(l) + " of variable " + std::to_string(v) + " is out of range [0, " +
              std::to_string(cardinalities[v]) + ")");
    out.emplace_back(static_cast<NodeId>(v), static_cast<Label>(l));
  }
  return out;
}

/// The model of a parsed file: repeated factors summed, tables deduplicated, edges in order of first appearance.
inline TableModel<double> to_table_model(const UaiFile& f) {
  TableModelBuilder<double> b(f.cardinalities);
  std::vector<double> buf;
  for (const UaiFactor& fac : f.factors) {
    try {
      const double* t = f.energies(fac);
      if (fac.scope.empty()) {
        b.add_constant(t[0]);
      } else if (fac.scope.size() == 1) {
        b.add_unary(fac.scope[0], t, f.table_size(fac));
      } else {
        b.add_pairwise(fac.scope[0], fac.scope[1], t, f.table_size(fac));
      }
    } catch (const ModelError& e) {
      throw ParseError(f.name, fac.line, e.what());
    }
  }
  return std::move(b).build();
}

/// Clamps variables: every label but the evidence label gets cost +inf.
template <class Model>
void clamp_evidence(Model& m, const std::vector<std::pair<NodeId, Label>>& evidence) {
  for (const auto& [v, l] : evidence)
    for (Label k = 0; k < m.num_labels(v); ++k)
      if (k != l) m.mutable_unaries().set(v, k, infinity<value_type_t<Model>>());
}

/// Reads a model file, optionally clamping the variables of an evidence file ("" for none).
inline TableModel<double> read_uai(const std::string& path, UaiDomain domain = UaiDomain::automatic,
                                   const std::string& evidence_path = "") {
  const UaiFile f = read_uai_file(path, domain);
  TableModel<double> m = to_table_model(f);
  if (!evidence_path.empty()) clamp_evidence(m, parse_uai_evidence(read_text_file(evidence_path), evidence_path, f.cardinalities));
  return m;
}

/// UAI text of any sparse model: one unary factor per node, one pairwise factor per edge, the constant as an arity-0
/// factor when it is not zero. In the probability domain an energy of +inf is written as potential 0; other energies
/// as exp(-E), which under- or overflows for |E| beyond about 700: write such models in the log domain.
template <class M>
std::string format_uai(const M& m, UaiDomain domain) {
  if (domain == UaiDomain::automatic) domain = UaiDomain::probability;
  std::ostringstream os;
  os.precision(17);
  const std::size_t n = m.num_nodes();
  const auto& g = m.graph();
  const bool has_constant = m.constant() != 0;
  os << "MARKOV\n" << n << "\n";
  for (std::size_t u = 0; u < n; ++u) os << m.num_labels(static_cast<NodeId>(u)) << (u + 1 < n ? " " : "");
  os << "\n" << (n + g.num_edges() + (has_constant ? 1 : 0)) << "\n";
  for (std::size_t u = 0; u < n; ++u) os << "1 " << u << "\n";
  for (std::size_t e = 0; e < g.num_edges(); ++e) {
    const Edge ed = g.edge(static_cast<EdgeId>(e));
    os << "2 " << ed.u << " " << ed.v << "\n";
  }
  if (has_constant) os << "0\n";
  auto put = [&](double energy) {
    if (domain == UaiDomain::probability) {
      if (is_plus_infinity(energy)) os << "0"; else os << std::exp(-energy);
    } else {
      if (is_plus_infinity(energy)) os << "-inf"; else os << -energy;
    }
  };
  for (std::size_t u = 0; u < n; ++u) {
    const auto uu = static_cast<NodeId>(u);
    os << "\n" << m.num_labels(uu) << "\n";
    for (Label l = 0; l < m.num_labels(uu); ++l) {
      if (l > 0) os << " ";
      put(static_cast<double>(m.unary(uu, l)));
    }
    os << "\n";
  }
  for (std::size_t e = 0; e < g.num_edges(); ++e) {
    const Edge ed = g.edge(static_cast<EdgeId>(e));
    const Label lu = m.num_labels(ed.u), lv = m.num_labels(ed.v);
    os << "\n" << static_cast<std::size_t>(lu) * lv << "\n";
    for (Label a = 0; a < lu; ++a) {
      for (Label b = 0; b < lv; ++b) {
        if (b > 0) os << " ";
        put(static_cast<double>(pairwise_cost(m, static_cast<EdgeId>(e), ed.u, ed.v, a, b)));
      }
      os << "\n";
    }
  }
  if (has_constant) {
    os << "\n1\n";
    put(static_cast<double>(m.constant()));
    os << "\n";
  }
  return os.str();
}

/// Writes a model as a UAI file (gzip when the name ends in ".gz"). Under automatic the name decides the domain.
template <class M>
void write_uai(const std::string& path, const M& m, UaiDomain domain = UaiDomain::automatic) {
  write_text_file(path, format_uai(m, uai_domain_for(path, domain)));
}

}  // namespace gmopt
