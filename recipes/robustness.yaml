# The perturbation suite's robustness table (docs/RESULTS.md, the robustness section): the expert, the random
# policy and the best trained rynn policy on the spatial suite at level 2, clean and under every factor of
# eval/perturbations/, on the same held-out episodes (init states 40..).
#   rynn-pipeline recipes/robustness.yaml
#   rynn-pipeline recipes/robustness.yaml vars.policy_episodes=10          (the trained policy on 10 per task)
title: "Robustness at level {level} on the {suite} suite"
out: runs/robustness
vars:
  suite: spatial
  tasks: "0,1,2,3,4,5,6,7,8,9"
  level: 2
  first_heldout: 40
  episodes: 10                   # per task, for the built-in policies
  policy_episodes: 2             # per task, for the trained policy (11 runs of 220 steps: about 18 minutes)
  policy: runs/ladder/small_grouped/checkpoints/last   # the best rung of docs/RESULTS.md, section 7
  eval_seed: 7
  workers: 1
stages:
  - name: "eval_{name}"
    foreach: [{name: [expert, random]}]
    run: [rynn-eval, --policy, "{name}", --suite, "{suite}", --tasks, "{tasks}", --episodes, "{episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64",
          --perturb, all, --level, "{level}", --out, "{out}/{name}"]
    outputs: ["{out}/{name}/results.json"]
  - name: eval_rynn
    run: [rynn-eval, --policy, "{policy}", --mode, continuous, --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{policy_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --perturb, all, --level, "{level}", --out, "{out}/rynn"]
    outputs: ["{out}/rynn/results.json"]
