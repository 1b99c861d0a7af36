#pragma once
// A small dataset of real clips for the tests that train a tiny model: the chosen clips of a full
// dataset with their labels, split, origins and provenance, and the full dataset's statistics.
#include <vector>

#include "motion/dataset.hpp"

namespace natlab::test {

// `clips`: indices into `full`; each keeps its own split.
inline Dataset dataset_subset(const Dataset& full, const std::vector<int>& clips) {
  Dataset ds = full;
  ds.clips.clear(), ds.labels.clear(), ds.is_test.clear(), ds.origins.clear(),
      ds.provenance.clear();
  for (int i : clips) {
    const auto u = static_cast<std::size_t>(i);
    ds.clips.insert(ds.clips.end(), full.clip(i), full.clip(i) + full.clip_floats());
    ds.labels.push_back(full.labels[u]);
    ds.is_test.push_back(full.is_test[u]);
    ds.origins.insert(ds.origins.end(), &full.origins[u * 3], &full.origins[u * 3] + 3);
    ds.provenance.push_back(full.provenance[u]);
  }
  return ds;
}

}  // namespace natlab::test
