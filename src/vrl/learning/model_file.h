#pragma once
// The model file: what a learner learned, bit for bit, in a versioned self-describing container.
//
// Layout (little-endian):
//   8 bytes  magic "VRLMODEL"
//   u32      format version: 1 for the actor-critic (kModelFormatVersion), 2 for another
//            learner, whose header names it ("learner")
//   u32      header length H
//   H bytes  JSON header: state names and units, mu, unit count, array layout, provenance
//   doubles  version 1: centres (K x 4, unit-major, state units), critic weights v (K), actor
//            weights w (K); version 2, "linear": the gains (4) and the search's sigma;
//            "lqr": the gains (4), the fit's Gram matrix (6 x 6) and cross products (6 x 4)
//   u64      FNV-1a checksum of every byte before it

#include <string>

#include <nlohmann/json.hpp>

#include "vrl/learning/actor_critic.h"
#include "vrl/learning/learner.h"

namespace vrl::learning {

inline constexpr unsigned kModelFormatVersion = 1;
/// The version of a model file of a learner other than the actor-critic.
inline constexpr unsigned kLearnerModelFormatVersion = 2;

/// Writes the model atomically (to a temporary file, then renamed), so a crash never leaves a
/// half-written model under `path`. `provenance` is stored verbatim in the header.
void save_model(const Model& model, const nlohmann::json& provenance, const std::string& path);

/// The same for any learner's model: the actor-critic's as above, another's as version 2.
void save_model(const LearnedModel& model, const nlohmann::json& provenance, const std::string& path);

struct LoadedModel {
  Model model;            ///< the actor-critic's (empty in another learner's file)
  LearnerKind kind = LearnerKind::kActorCritic;
  LinearPolicy linear;    ///< the linear learner's (kLinear)
  LqrModel lqr;           ///< the model-based learner's (kLqr)
  nlohmann::json header;  ///< the whole header, provenance included
  LearnedModel learned() const;
};

/// Reads a model file. Throws core::InputError naming the problem for a missing file, a file
/// that is not a vrl model, another format version, a truncated or corrupted file.
LoadedModel load_model(const std::string& path);

/// The same checks on a model file's bytes held in memory (a record stores the initial model
/// whole); `name` names them in messages.
LoadedModel parse_model(const std::string& bytes, const std::string& name);

}  // namespace vrl::learning
