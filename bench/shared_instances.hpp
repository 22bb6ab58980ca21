#pragma once
// The shared MRF instances as the benchmarks load them: read once per process and kept, so that a benchmark's
// timed loop never includes reading a file.
#include <map>
#include <memory>
#include <string>

#include "gmopt/io/uai.hpp"
#include "gmopt/model/convert.hpp"
#include "gmopt/model/parametric_model.hpp"

namespace gmopt::bench {

/// The instance at `rel` under ../shared/data/mrf as a Potts model (it must be one).
inline const PottsModel<double>& potts_instance(const std::string& rel) {
  static std::map<std::string, std::unique_ptr<PottsModel<double>>> cache;
  auto& slot = cache[rel];
  if (!slot)
    slot = std::make_unique<PottsModel<double>>(*as_potts(read_uai(std::string(GMOPT_SHARED_DATA_DIR) + "/mrf/" + rel)));
  return *slot;
}

}  // namespace gmopt::bench
