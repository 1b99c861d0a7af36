#pragma once
// Internal to generator/: the "samples" part of evaluate (generator/sample_check.cpp).
#include <nlohmann/json.hpp>

#include "generator/model.hpp"

namespace natlab {

// Draws check.samples motions by check.sampling and measures them, the clean test clips and the
// training clips: k-NN precision/recall against the training clips, class coverage, standing,
// backwards, gesture and walking figures, nearest-training-clip distances.
nlohmann::json check_samples(const Model& model, const Dataset& dataset, const SampleCheck& check);

}  // namespace natlab
