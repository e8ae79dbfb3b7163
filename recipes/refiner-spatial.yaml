# GeoRefiner on the spatial suite (docs/RESULTS.md, the GeoRefiner section): stages 1 and 2 on expert episodes of
# init states 0..{train_episodes}-1, then the noisy-expert base with and without the refiner on held-out init
# states 40..44 (the same episodes and seeds).
#   rynn-pipeline recipes/refiner-spatial.yaml
#   rynn-pipeline recipes/refiner-spatial.yaml vars.stage2_steps=3000        (a longer stage 2)
# The data-and-steps lever (stage2_long: 3x the episodes, 3x the steps, from the same stage 1) and the perturbed
# rows at level 2 (the ten factors, {perturbed_episodes} episodes a task each):
#   rynn-pipeline recipes/refiner-spatial.yaml --only stage2_long,eval_refined_long
#   rynn-pipeline recipes/refiner-spatial.yaml --only eval_noisy_expert_perturbed,eval_refined_long_perturbed
title: "GeoRefiner over the noisy expert on the {suite} suite"
out: runs/refiner-spatial
vars:
  suite: spatial
  tasks: "0,1,2,3,4,5,6,7,8,9"
  train_episodes: 10             # expert episodes per task for stages 1 and 2 (init states 0..9)
  stage1_steps: 600
  stage2_steps: 1500
  first_heldout: 40
  heldout_episodes: 5
  eval_seed: 7
  workers: 1
  long_episodes: 30              # stage2_long: init states 0..29 of every task
  stage2_long_steps: 3000
  perturbed_episodes: 1          # per task and factor: 10 episodes a factor row, 100 over the ten factors
  level: 2
  # the best trained rynn policy as the base (docs/RESULTS.md section 11): its discrete head, 32 of these 100
  # episodes without the refiner (runs/ladder/eval/small_dart_xyz_discrete, rynn-pipeline recipes/ladder.yaml)
  rynn_base: runs/ladder/small_dart_xyz/checkpoints/last
  rynn_mode: discrete
  rynn_episodes: 10              # per task: init states 40-49, the ladder's 100 held-out episodes
  accelerate_config: recipes/accelerate/cpu.yaml
stages:
  - name: stage1
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage1.yaml, "out={out}/stage1", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage1_steps}"]
    outputs: ["{out}/stage1/refiner"]
  - name: stage2
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2", "init_from={out}/stage1/refiner", "data.suite={suite}",
          "data.episodes={train_episodes}", "train.steps={stage2_steps}"]
    outputs: ["{out}/stage2/refiner"]
  - name: eval_noisy_expert
    run: [rynn-eval, --policy, noisy-expert, --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64",
          --out, "{out}/eval/noisy_expert"]
    outputs: ["{out}/eval/noisy_expert/results.json"]
  - name: eval_refined
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/stage2/refiner", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64", --out, "{out}/eval/refined"]
    outputs: ["{out}/eval/refined/results.json"]
  - name: stage2_long
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_long", "init_from={out}/stage1/refiner", "data.suite={suite}",
          "data.episodes={long_episodes}", "train.steps={stage2_long_steps}"]
    outputs: ["{out}/stage2_long/refiner"]
  - name: eval_refined_long
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/stage2_long/refiner", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64", --out, "{out}/eval/refined_long"]
    outputs: ["{out}/eval/refined_long/results.json"]
  - name: eval_noisy_expert_perturbed
    run: [rynn-eval, --policy, noisy-expert, --suite, "{suite}", --tasks, "{tasks}", --episodes, "{perturbed_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64",
          --perturb, all, --level, "{level}", --out, "{out}/eval/noisy_expert_perturbed"]
    outputs: ["{out}/eval/noisy_expert_perturbed/results.json"]
  - name: eval_refined_long_perturbed
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/stage2_long/refiner", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{perturbed_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64", --perturb, all, --level, "{level}",
          --out, "{out}/eval/refined_long_perturbed"]
    outputs: ["{out}/eval/refined_long_perturbed/results.json"]
  # The best rynn policy as the base, on the ladder's 100 held-out episodes (its row without the refiner is the
  # ladder's eval_small_dart_xyz_discrete):
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only eval_rynn_refined_long
  - name: eval_rynn_refined_long
    run: [rynn-eval, --policy, "{rynn_base}", --mode, "{rynn_mode}", --refiner, "{out}/stage2_long/refiner",
          --suite, "{suite}", --tasks, "{tasks}", --episodes, "{rynn_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/rynn_refined_long"]
    outputs: ["{out}/eval/rynn_refined_long/results.json"]
  # Stage 2's second source of nominal chunks (seed 000, Method: stage 2): stage2_long's data and steps, with half of
  # the nominal chunks the rynn base's own predictions on the recorded expert states (rynn/refine/base_chunks.py,
  # cached beside the data), labelled by the expert's chunk. It needs the ladder's trained rynn base:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_onpolicy,eval_rynn_refined_onpolicy
  # chunk_anchor stays `end` (refiner-stage2.yaml), as for stage2_long: the rynn base is used step-wise, its
  # select_action at each recorded step (its chunk played out) joining a window of the last K, as RefinedPolicy
  # forms it in eval_rynn_refined_long.
  - name: stage2_onpolicy
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_onpolicy", "init_from={out}/stage1/refiner",
          "data.suite={suite}", "data.episodes={long_episodes}", "train.steps={stage2_long_steps}",
          "data.base_policy={rynn_base}", "data.base_options.mode={rynn_mode}", "data.base_fraction=0.5"]
    outputs: ["{out}/stage2_onpolicy/refiner"]
  - name: eval_rynn_refined_onpolicy
    run: [rynn-eval, --policy, "{rynn_base}", --mode, "{rynn_mode}", --refiner, "{out}/stage2_onpolicy/refiner",
          --suite, "{suite}", --tasks, "{tasks}", --episodes, "{rynn_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/rynn_refined_onpolicy"]
    outputs: ["{out}/eval/rynn_refined_onpolicy/results.json"]
