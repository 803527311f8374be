#pragma once
// The model file: both networks, bit for bit, in a versioned self-describing container.
//
// Layout (little-endian):
//   8 bytes  magic "VRLMODEL"
//   u32      format version (kModelFormatVersion)
//   u32      header length H
//   H bytes  JSON header: state names and units, mu, unit count, array layout, provenance
//   doubles  centres (K x 4, unit-major, state units), critic weights v (K), actor weights w (K)
//   u64      FNV-1a checksum of every byte before it

#include <string>

#include <nlohmann/json.hpp>

#include "vrl/learning/actor_critic.h"

namespace vrl::learning {

inline constexpr unsigned kModelFormatVersion = 1;

/// Writes the model atomically (to a temporary file, then renamed), so a crash never leaves a
/// half-written model under `path`. `provenance` is stored verbatim in the header.
void save_model(const Model& model, const nlohmann::json& provenance, const std::string& path);

struct LoadedModel {
  Model model;
  nlohmann::json header;  ///< the whole header, provenance included
};

/// Reads a model file. Throws core::InputError naming the problem for a missing file, a file
/// that is not a vrl model, another format version, a truncated or corrupted file.
LoadedModel load_model(const std::string& path);

/// The same checks on a model file's bytes held in memory (a record stores the initial model
/// whole); `name` names them in messages.
LoadedModel parse_model(const std::string& bytes, const std::string& name);

}  // namespace vrl::learning
