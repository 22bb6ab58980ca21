// libFuzzer target for the UAI, evidence and MAP readers: any input either parses or throws ParseError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "gmopt/io/map_file.hpp"
#include "gmopt/io/uai.hpp"
#include "gmopt/model/energy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  // The first byte picks the domain, so both are fuzzed from one corpus.
  const gmopt::UaiDomain domain = size > 0 && (data[0] & 1) ? gmopt::UaiDomain::log : gmopt::UaiDomain::probability;
  try {
    const gmopt::UaiFile f = gmopt::parse_uai(text, "fuzz.uai", domain);
    std::size_t labels = 0;
    for (gmopt::Label k : f.cardinalities) labels += k;
    if (labels > (1u << 20)) return 0;  // valid but too big for the fuzzer's memory limit
    const auto m = gmopt::to_table_model(f);
    gmopt::Labeling x(m.num_nodes(), 0);
    (void)gmopt::energy(m, x);
    (void)gmopt::uai_energy(f, x);
    (void)gmopt::parse_uai_evidence(text, "fuzz.evid", f.cardinalities);
  } catch (const gmopt::ParseError&) {
  } catch (const gmopt::ModelError&) {
  }
  try {
    (void)gmopt::parse_map_labeling(text, "fuzz.MAP");
  } catch (const gmopt::ParseError&) {
  }
  return 0;
}
