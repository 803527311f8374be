#include "vrl/experiment/replay.h"

#include <fmt/format.h>

#include <memory>

#include "vrl/core/build_info.h"
#include "vrl/core/check.h"
#include "vrl/envs/io_record.h"
#include "vrl/learning/model_file.h"

namespace vrl::experiment {

ReplayResult replay_run(const std::filesystem::path& record, RunOptions options,
                        const std::atomic<bool>* user_stop,
                        const std::atomic<bool>* user_stop_now) {
  envs::ReplayEnv env(record);
  const auto& h = env.header();
  const auto fail = [&](const std::string& why) {
    return core::InputError(fmt::format("record '{}': {}", record.string(), why));
  };
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(h.meta);
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("its description is not JSON: ") + e.what());
  }
  if (!meta.is_object() || meta.value("format", "") != "vrl-io/1" ||
      !meta.contains("config_toml") || !meta["config_toml"].is_string()) {
    throw fail("its description is not a vrl run's (format vrl-io/1 with the run's config)");
  }
  const std::string toml = meta["config_toml"].get<std::string>();
  const Config c = config_from_text(toml, record.string() + " (its config)");
  // the config as this vrl reads and writes it must be the recorded one, or the learner differs
  if (to_toml(c) != toml) throw fail("its config does not read back the same in this vrl version");
  if (to_string(c.run.env) != h.env_name) {
    throw fail(fmt::format("its config's run.env is \"{}\", its environment \"{}\"", to_string(c.run.env),
                           h.env_name));
  }
  ReplayResult r;
  // what the description claims and the replay cannot show: said, not refused
  const auto hash = meta.value("config_hash", nlohmann::json(nullptr));
  if (!hash.is_string()) {
    r.warnings.push_back(fmt::format("record '{}' holds no config hash: it cannot be told from an edited one",
                                     record.string()));
  } else if (hash.get<std::string>() != config_hash(toml)) {
    r.warnings.push_back(fmt::format("record '{}': its config hash {} is not its config's ({}): the record was "
                                     "edited or damaged",
                                     record.string(), hash.get<std::string>(), config_hash(toml)));
  }
  const auto prov = meta.value("provenance", nlohmann::json(nullptr));
  const auto version = prov.is_object() ? prov.value("version", nlohmann::json(nullptr)) : nlohmann::json(nullptr);
  if (!version.is_string()) {
    r.warnings.push_back(fmt::format("record '{}' names no vrl version", record.string()));
  } else if (version.get<std::string>() != core::version()) {
    r.warnings.push_back(fmt::format("record '{}' was written by vrl {}, this is vrl {}: a difference may be the "
                                     "versions'",
                                     record.string(), version.get<std::string>(), core::version()));
  }
  auto initial = std::make_shared<InitialModel>();
  initial->record = meta.value("init_model", nlohmann::json(nullptr));
  if (!h.attachment.empty()) {
    initial->model =
        learning::parse_model(h.attachment, record.string() + " (its initial model)").learned();
  } else if (!initial->record.is_null()) {
    throw fail("it names an initial model but does not hold it");
  }
  env.pass_user_stop(user_stop, user_stop_now);
  options.initial = initial;
  options.init_model.clear();
  options.record_io = false;
  options.stop = env.stop();
  options.stop_now = env.stop_now();
  options.summary_extra["replay"] = {
      {"record", record.string()},
      {"recorded_trials", env.trials()},
      {"torn", env.torn().empty() ? nlohmann::json(nullptr) : nlohmann::json(env.torn())},
      {"recorded_provenance", meta.value("provenance", nlohmann::json(nullptr))},
      {"recorded_hardware_plugin", meta.value("hardware_plugin", nlohmann::json(nullptr))}};
  r.recorded_trials = env.trials();
  r.torn = env.torn();
  r.summary = run_learning(c, env, options);
  // the learner ended (its trial cap, its stop rule) before the record did: what follows was
  // never the recorded learner's and is not replayed, which is said, not passed over
  if (!r.summary.interrupted && env.played() < env.trials()) {
    const int extra = env.trials() - env.played();
    r.warnings.push_back(fmt::format("record '{}' holds {} trial{} past the run's end (the learner stopped after "
                                     "trial {}: its trial cap or stop rule): appended to the record, not replayed",
                                     record.string(), extra, extra == 1 ? "" : "s", r.summary.trials));
  }
  return r;
}

}  // namespace vrl::experiment
