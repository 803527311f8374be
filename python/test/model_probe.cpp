// The C++ learner's own V(s) and mean action for python/test/test_model.py: for each state
// read from stdin (four hex floats a line), one decision of an ActorCritic on the loaded
// model with the exploration off (learner.sigma_max = 0), printed as "V u" in hex floats.
// A trial's first decision learns nothing, so V and u are the model's as the learner sees it.

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "vrl/core/rng.h"
#include "vrl/experiment/config.h"
#include "vrl/learning/actor_critic.h"
#include "vrl/learning/model_file.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: model_probe MODEL [CONFIG] < states\n");
    return 2;
  }
  try {
    const auto c = vrl::experiment::load_config(argc > 2 ? argv[2] : "", {"learner.sigma_max=0.0"});
    vrl::learning::ActorCritic learner(c.learner, vrl::learning::load_model(argv[1]).model);
    vrl::core::Rng rng(1);
    vrl::learning::State s;
    while (std::scanf("%la %la %la %la", &s[0], &s[1], &s[2], &s[3]) == 4) {
      learner.begin_trial();
      const auto d = learner.decide(s, 0.0, rng);
      std::printf("%a %a\n", d.value, d.u_m);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "model_probe: %s\n", e.what());
    return 2;
  }
  return 0;
}
