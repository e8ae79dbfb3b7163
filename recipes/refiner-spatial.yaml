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
  # the best trained rynn policy as the base (docs/RESULTS.md section 14): the continuous head of
  # small_dart_xyz_short_refit_full, 46 of these 100 episodes without the refiner
  # (runs/ladder/eval/small_dart_xyz_short_refit_full_continuous, rynn-pipeline recipes/ladder.yaml). Section 12's
  # eval_rynn_refined_long ran on section 11's: vars.rynn_base=runs/ladder/small_dart_xyz/checkpoints/last
  # vars.rynn_mode=discrete
  rynn_base: runs/ladder/small_dart_xyz_short_refit_full
  rynn_mode: continuous
  dagger_episodes: 20            # stage2_dagger: init states 0..19 of every task, driven by the rynn base
  dagger_cut_steps: 60           # stage2_dagger_noisy_agg_cut: every recorded episode cut after this many steps
  rynn_episodes: 10              # per task: init states 40-49, the ladder's 100 held-out episodes
  ablation_episodes: 10          # per task: the ablations' evaluations on init states 40-49, 100 episodes
  first_validation: 30           # seed selection's validation episodes: init states 30-39, used by no training
  stage3_suite: object           # stage 3's held-out suite: only the adapter tunes on its trajectories
  stage3_episodes: 10            # per task: 100 trajectories (init states 0-9)
  stage3_steps: 200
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
  # DAgger's data for stage 2 (the next source after stage2_onpolicy, whose nominal chunks are the base's actions on
  # the expert's states): the rynn base drives the recording ({dagger_episodes} init states a task from 0), the
  # expert's shadow action labels each step (data.driver, rynn/refine/data.py), and half of the nominal chunks are
  # the base's own actions on those states, the other half synthetic errors on the labels:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dagger,eval_rynn_refined_dagger
  - name: stage2_dagger
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger", "init_from={out}/stage1/refiner",
          "data.suite={suite}", "data.episodes={dagger_episodes}", "train.steps={stage2_long_steps}",
          "data.driver={rynn_base}", "data.driver_options.mode={rynn_mode}",
          "data.base_policy={rynn_base}", "data.base_options.mode={rynn_mode}", "data.base_fraction=0.5"]
    outputs: ["{out}/stage2_dagger/refiner"]
  - name: eval_rynn_refined_dagger
    run: [rynn-eval, --policy, "{rynn_base}", --mode, "{rynn_mode}", --refiner, "{out}/stage2_dagger/refiner",
          --suite, "{suite}", --tasks, "{tasks}", --episodes, "{rynn_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/rynn_refined_dagger"]
    outputs: ["{out}/eval/rynn_refined_dagger/results.json"]
  # The rynn base and its on-policy refiner under the perturbation suite at level {level} (the ten factors,
  # {perturbed_episodes} episode a task and factor, init states from 40), as eval_noisy_expert_perturbed:
  #   rynn-pipeline recipes/refiner-spatial.yaml --only eval_rynn_perturbed,eval_rynn_refined_onpolicy_perturbed
  - name: eval_rynn_perturbed
    run: [rynn-eval, --policy, "{rynn_base}", --mode, "{rynn_mode}", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{perturbed_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --perturb, all, --level, "{level}", --out, "{out}/eval/rynn_perturbed"]
    outputs: ["{out}/eval/rynn_perturbed/results.json"]
  - name: eval_rynn_refined_onpolicy_perturbed
    run: [rynn-eval, --policy, "{rynn_base}", --mode, "{rynn_mode}", --refiner, "{out}/stage2_onpolicy/refiner",
          --suite, "{suite}", --tasks, "{tasks}", --episodes, "{perturbed_episodes}", --first-init-state,
          "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}", --perturb, all, --level, "{level}",
          --out, "{out}/eval/rynn_refined_onpolicy_perturbed"]
    outputs: ["{out}/eval/rynn_refined_onpolicy_perturbed/results.json"]
  # The seed's ablations (Experiments: ablations), each stage 2 changed in one thing: without the gate (gamma = 1),
  # without the region tokens (C = G), without stage 1 (the refiner from scratch), and 3 trajectories a task instead
  # of 10 (30 against 100). They share stage 1's recording (data_dir) and stage 2's steps, and are evaluated with
  # stage 2 and the bare noisy expert on the same 100 held-out episodes (init states 40-49):
  # stage2_lgate0 is not one of the seed's ablations but the lever they point to: the gate kept, its L1 term off
  # (lambda_gate 0), since the trained gate stays nearly shut (benchmarks/refiner_gate.py).
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage1,stage2,stage2_nogate,stage2_noregions,stage2_nostage1,stage2_traj3,stage2_lgate0
  #   rynn-pipeline recipes/refiner-spatial.yaml --only eval_ablation_noisy_expert,eval_ablation_stage2,eval_ablation_stage2_nogate,eval_ablation_stage2_noregions,eval_ablation_stage2_nostage1,eval_ablation_stage2_traj3,eval_ablation_stage2_lgate0
  - name: "stage2_{ablation}"
    foreach: [{ablation: [nogate], change: ["model.use_gate=false"]},
              {ablation: [noregions], change: ["model.use_regions=false"]},
              {ablation: [traj3], change: ["data.episodes=3"]},
              {ablation: [lgate0], change: ["model.lambda_gate=0.0"]}]
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_{ablation}", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage1", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "{change}"]
    outputs: ["{out}/stage2_{ablation}/refiner"]
  # without stage 1: stage 1's model keys (refiner-stage1.yaml) given here, since nothing is initialised from it
  - name: stage2_nostage1
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_nostage1", init_from=null, "data_dir={out}/stage1",
          "data.suite={suite}", "data.episodes={train_episodes}", "train.steps={stage2_steps}", model.chunk_size=8,
          model.chunk_anchor=end, model.hidden=64, model.heads=4, model.image_size=64, model.patch=8,
          model.region_queries=4]
    outputs: ["{out}/stage2_nostage1/refiner"]
  - name: eval_ablation_noisy_expert
    run: [rynn-eval, --policy, noisy-expert, --suite, "{suite}", --tasks, "{tasks}", --episodes, "{ablation_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64",
          --out, "{out}/eval/ablation_noisy_expert"]
    outputs: ["{out}/eval/ablation_noisy_expert/results.json"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2, stage2_nogate, stage2_noregions, stage2_nostage1, stage2_traj3, stage2_lgate0]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # Stage 3, the transfer (seed 000, stage 3): stage 2's refiner, trained on spatial, with only its benchmark adapter
  # tuned on {stage3_episodes} trajectories a task of the {stage3_suite} suite; the noisy expert on that suite's
  # held-out init states 40-49 bare, with the spatial refiner as it is, and with the tuned one:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage3,eval_transfer_noisy_expert,eval_transfer_stage2,eval_transfer_stage3
  - name: stage3
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage3.yaml, "out={out}/stage3", "init_from={out}/stage2/refiner",
          "data.suite={stage3_suite}", "data.episodes={stage3_episodes}", "train.steps={stage3_steps}"]
    outputs: ["{out}/stage3/refiner"]
  - name: eval_transfer_noisy_expert
    run: [rynn-eval, --policy, noisy-expert, --suite, "{stage3_suite}", --episodes, "{ablation_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64",
          --out, "{out}/eval/transfer_noisy_expert"]
    outputs: ["{out}/eval/transfer_noisy_expert/results.json"]
  - name: "eval_transfer_{run}"
    foreach: [{run: [stage2, stage3]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{stage3_suite}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/transfer_{run}"]
    outputs: ["{out}/eval/transfer_{run}/results.json"]
  # DAgger on the noisy-expert base (section 8's lever for its compounding error): stage 2 unchanged (its 100
  # trajectories, init states 0-9, its steps) except that the noisy expert drives the recording and the expert,
  # shadowing it, labels every step. The nominal chunks stay synthetic (a sim-only base has no predictions on
  # recorded steps), so the refiner is trained on the states its base visits. The same without the gate shares
  # that recording. Both are evaluated on the ablations' 100 held-out episodes, beside eval_ablation_noisy_expert:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dagger_noisy,eval_ablation_stage2_dagger_noisy
  - name: stage2_dagger_noisy
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger_noisy", "init_from={out}/stage1/refiner",
          "data.suite={suite}", "data.episodes={train_episodes}", "train.steps={stage2_steps}",
          "data.driver=noisy-expert"]
    outputs: ["{out}/stage2_dagger_noisy/refiner"]
  - name: stage2_dagger_noisy_nogate
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger_noisy_nogate", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dagger_noisy", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "data.driver=noisy-expert", "model.use_gate=false"]
    outputs: ["{out}/stage2_dagger_noisy_nogate/refiner"]
  # DAgger's aggregation (data.aggregate): stage2_dagger_noisy trained on its driven recording and the expert's own
  # recording of the same 100 episodes together, since 96 of the 100 driven episodes run to the step limit and
  # 98% of their steps are a failed episode's:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dagger_noisy_agg,eval_ablation_stage2_dagger_noisy_agg
  - name: stage2_dagger_noisy_agg
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger_noisy_agg", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dagger_noisy", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "data.driver=noisy-expert", "data.aggregate=true"]
    outputs: ["{out}/stage2_dagger_noisy_agg/refiner"]
  # The union with every episode cut after {dagger_cut_steps} steps (data.max_steps; the expert's own take 33 on
  # average): the driven steps are then the approach and the first grasp, not a failure's aftermath:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dagger_noisy_agg_cut,eval_ablation_stage2_dagger_noisy_agg_cut
  - name: stage2_dagger_noisy_agg_cut
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger_noisy_agg_cut", "init_from={out}/stage1/refiner",
          "data.suite={suite}", "data.episodes={train_episodes}", "train.steps={stage2_steps}",
          "data.driver=noisy-expert", "data.aggregate=true", "data.max_steps={dagger_cut_steps}"]
    outputs: ["{out}/stage2_dagger_noisy_agg_cut/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dagger_noisy, stage2_dagger_noisy_nogate, stage2_dagger_noisy_agg,
                     stage2_dagger_noisy_agg_cut]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # The data-and-steps lever without the gate, on the ablations' 100 episodes: stage2_long (300 trajectories, 3000
  # steps) as it is and with gamma = 1 (the best ablation, stage2_nogate's lever):
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_long,stage2_long_nogate,eval_ablation_stage2_long,eval_ablation_stage2_long_nogate
  - name: stage2_long_nogate
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_long_nogate", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_long", "data.suite={suite}", "data.episodes={long_episodes}",
          "train.steps={stage2_long_steps}", "model.use_gate=false"]
    outputs: ["{out}/stage2_long_nogate/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_long, stage2_long_nogate]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # The driver's executed actions as the nominal chunks of its own steps (data.nominal_executed; half of the driven
  # steps' chunks, the other half synthetic): the noisy expert's real errors on the states they led to, as the seed's
  # real base predictions. The recording keeps them (`executed`), so it is made again in its own folder. Alone, and
  # in DAgger's union with the expert's own episodes (their chunks all synthetic):
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dagger_noisy_exec,eval_ablation_stage2_dagger_noisy_exec
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dagger_noisy_agg_exec,eval_ablation_stage2_dagger_noisy_agg_exec
  - name: stage2_dagger_noisy_exec
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger_noisy_exec", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dagger_noisy_exec", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "data.driver=noisy-expert", "data.nominal_executed=true",
          "data.base_fraction=0.5"]
    outputs: ["{out}/stage2_dagger_noisy_exec/refiner"]
  - name: stage2_dagger_noisy_agg_exec
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger_noisy_agg_exec", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dagger_noisy_exec", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "data.driver=noisy-expert", "data.nominal_executed=true",
          "data.base_fraction=0.5", "data.aggregate=true"]
    outputs: ["{out}/stage2_dagger_noisy_agg_exec/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dagger_noisy_exec, stage2_dagger_noisy_agg_exec]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # DAgger's next round (data.driver_refiner): the noisy expert acts through stage2_nogate's refiner (28 of 100), so
  # the recorded states are the refined policy's own (a lift it slowed to nothing, say), labelled by the expert; in
  # the union with the expert's own episodes, without the gate, from stage 1. The one lever against stage2_nogate:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dagger_refined,eval_ablation_stage2_dagger_refined
  - name: stage2_dagger_refined
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger_refined", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dagger_refined", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "model.use_gate=false", "data.driver=noisy-expert",
          "data.driver_refiner={out}/stage2_nogate/refiner", "data.aggregate=true"]
    outputs: ["{out}/stage2_dagger_refined/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dagger_refined]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # The same round with labels read from the state (data.labels: state, rynn/sim/experts/state_labels.py): the
  # scripted expert shadowing the refined policy labels 40% of its held-block frames open (benchmarks/dagger_labels.py
  # on the recording), because its phase is memory. The one lever against stage2_dagger_refined:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dagger_refined_state,eval_ablation_stage2_dagger_refined_state
  - name: stage2_dagger_refined_state
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger_refined_state", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dagger_refined", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "model.use_gate=false", "data.driver=noisy-expert",
          "data.driver_refiner={out}/stage2_nogate/refiner", "data.aggregate=true", "data.labels=state"]
    outputs: ["{out}/stage2_dagger_refined_state/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dagger_refined_state]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # DART for the refiner (data.action_noise): the expert's own 100 episodes with N(0, 0.3^2) on its executed
  # translation, labelled by its clean action, so the states leave its path (a slowed lift, a drifted carry) while
  # most episodes still succeed, where every DAgger recording above is mostly failures. The one lever against
  # stage2_nogate:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dart_nogate,eval_ablation_stage2_dart_nogate
  - name: stage2_dart_nogate
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dart_nogate", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dart_nogate", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "model.use_gate=false", "data.action_noise=0.3"]
    outputs: ["{out}/stage2_dart_nogate/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dart_nogate]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # ... and at perturbation level 2 (the ten factors, as eval_refined_long_perturbed; its bare row is
  # eval_noisy_expert_perturbed):
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only eval_noisy_expert_perturbed,eval_stage2_dart_nogate_perturbed
  - name: eval_stage2_dart_nogate_perturbed
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/stage2_dart_nogate/refiner", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{perturbed_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64", --perturb, all, --level, "{level}",
          --out, "{out}/eval/stage2_dart_nogate_perturbed"]
    outputs: ["{out}/eval/stage2_dart_nogate_perturbed/results.json"]
  # Training seeds 1-3 of stage2_nogate and stage2_dart_nogate (train.seed: the batches' and the synthetic errors'
  # draws), to see how much of the difference between the two is one run's luck:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_nogate_seed1,stage2_dart_nogate_seed1,eval_ablation_stage2_nogate_seed1,eval_ablation_stage2_dart_nogate_seed1
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_nogate_seed2,stage2_nogate_seed3,stage2_dart_nogate_seed2,stage2_dart_nogate_seed3,eval_ablation_stage2_nogate_seed2,eval_ablation_stage2_nogate_seed3,eval_ablation_stage2_dart_nogate_seed2,eval_ablation_stage2_dart_nogate_seed3
  - name: "{run}_seed{seed}"
    foreach: [{run: [stage2_nogate], extra: ["data.action_noise=0.0"], data: ["{out}/stage1"], seed: [1, 2, 3]},
              {run: [stage2_dart_nogate], extra: ["data.action_noise=0.3"], data: ["{out}/stage2_dart_nogate"],
               seed: [1, 2, 3]}]
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/{run}_seed{seed}", "init_from={out}/stage1/refiner",
          "data_dir={data}", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "model.use_gate=false", "{extra}", "train.seed={seed}"]
    outputs: ["{out}/{run}_seed{seed}/refiner"]
  - name: "eval_ablation_{run}_seed{seed}"
    foreach: [{run: [stage2_nogate, stage2_dart_nogate], seed: [1, 2, 3]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}_seed{seed}/refiner", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}_seed{seed}"]
    outputs: ["{out}/eval/ablation_{run}_seed{seed}/results.json"]
  # The ensemble of the four training seeds (seeds 0-3; --refiner with comma-separated folders, RefinerEnsemble in
  # rynn/refine/model.py): their corrections averaged, so one seed's luck weighs a quarter. Each, on the ablations'
  # 100 episodes, and DART's at perturbation level 2 (its bare row is eval_noisy_expert_perturbed):
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only eval_ensemble_stage2_nogate,eval_ensemble_stage2_dart_nogate,eval_ensemble_stage2_dart_nogate_perturbed
  - name: "eval_ensemble_{run}"
    foreach: [{run: [stage2_nogate, stage2_dart_nogate]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner,
          "{out}/{run}/refiner,{out}/{run}_seed1/refiner,{out}/{run}_seed2/refiner,{out}/{run}_seed3/refiner",
          --suite, "{suite}", --tasks, "{tasks}", --episodes, "{ablation_episodes}", --first-init-state,
          "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64",
          --out, "{out}/eval/ensemble_{run}"]
    outputs: ["{out}/eval/ensemble_{run}/results.json"]
  - name: eval_ensemble_stage2_dart_nogate_perturbed
    run: [rynn-eval, --policy, noisy-expert, --refiner,
          "{out}/stage2_dart_nogate/refiner,{out}/stage2_dart_nogate_seed1/refiner,{out}/stage2_dart_nogate_seed2/refiner,{out}/stage2_dart_nogate_seed3/refiner",
          --suite, "{suite}", --tasks, "{tasks}", --episodes, "{perturbed_episodes}", --first-init-state,
          "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64", --perturb, all,
          --level, "{level}", --out, "{out}/eval/ensemble_stage2_dart_nogate_perturbed"]
    outputs: ["{out}/eval/ensemble_stage2_dart_nogate_perturbed/results.json"]
  # DART with the gate, the seed's full refiner (stage 2 changed in data.action_noise only):
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dart,eval_ablation_stage2_dart
  - name: stage2_dart
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dart", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dart_nogate", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "data.action_noise=0.3"]
    outputs: ["{out}/stage2_dart/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dart]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # DART's noise level (data.action_noise; 0.3 above): 0.15 and 0.5, each recorded once and trained with seeds 0
  # and 1, so that the level is read against the seed-to-seed spread of 0.3's four seeds; 0.15, the best, with
  # seeds 2 and 3 too, and each of its four seeds at perturbation level 2 (the bare row: eval_noisy_expert_perturbed):
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dart_s15_nogate,stage2_dart_s15_nogate_seed1,eval_ablation_stage2_dart_s15_nogate,eval_ablation_stage2_dart_s15_nogate_seed1
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dart_s50_nogate,stage2_dart_s50_nogate_seed1,eval_ablation_stage2_dart_s50_nogate,eval_ablation_stage2_dart_s50_nogate_seed1
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dart_s15_nogate_seed2,stage2_dart_s15_nogate_seed3,eval_ablation_stage2_dart_s15_nogate_seed2,eval_ablation_stage2_dart_s15_nogate_seed3
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only eval_stage2_dart_s15_nogate_perturbed,eval_stage2_dart_s15_nogate_seed1_perturbed,eval_stage2_dart_s15_nogate_seed2_perturbed,eval_stage2_dart_s15_nogate_seed3_perturbed
  - name: "stage2_dart_{sigma}_nogate"
    foreach: [{sigma: [s15], noise: ["0.15"]}, {sigma: [s50], noise: ["0.5"]}]
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dart_{sigma}_nogate", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dart_{sigma}_nogate", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "model.use_gate=false", "data.action_noise={noise}"]
    outputs: ["{out}/stage2_dart_{sigma}_nogate/refiner"]
  - name: "stage2_dart_{sigma}_nogate_seed{seed}"
    foreach: [{sigma: [s15], noise: ["0.15"], seed: [1, 2, 3]}, {sigma: [s50], noise: ["0.5"], seed: [1]}]
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dart_{sigma}_nogate_seed{seed}",
          "init_from={out}/stage1/refiner", "data_dir={out}/stage2_dart_{sigma}_nogate", "data.suite={suite}",
          "data.episodes={train_episodes}", "train.steps={stage2_steps}", "model.use_gate=false",
          "data.action_noise={noise}", "train.seed={seed}"]
    outputs: ["{out}/stage2_dart_{sigma}_nogate_seed{seed}/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dart_s15_nogate, stage2_dart_s15_nogate_seed1, stage2_dart_s50_nogate,
                     stage2_dart_s50_nogate_seed1, stage2_dart_s15_nogate_seed2, stage2_dart_s15_nogate_seed3]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  - name: "eval_{run}_perturbed"
    foreach: [{run: [stage2_dart_s15_nogate, stage2_dart_s15_nogate_seed1, stage2_dart_s15_nogate_seed2,
                     stage2_dart_s15_nogate_seed3]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{perturbed_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "64", --perturb, all, --level, "{level}",
          --out, "{out}/eval/{run}_perturbed"]
    outputs: ["{out}/eval/{run}_perturbed/results.json"]
  # Stage 2's action loss nearly linear (model.action_beta 0.05 against smooth-L1's 1.0, under which every action
  # error of the suite is in the quadratic zone, which rewards small, hedged corrections): DART at 0.15 changed in
  # that alone, on its recording, with seeds 0 and 1:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dart_s15_beta05_nogate,eval_ablation_stage2_dart_s15_beta05_nogate
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dart_s15_beta05_nogate_seed1,eval_ablation_stage2_dart_s15_beta05_nogate_seed1
  - name: "stage2_dart_s15_beta05_nogate{suffix}"
    foreach: [{suffix: [""], seed: [0]}, {suffix: [_seed1], seed: [1]}]
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dart_s15_beta05_nogate{suffix}",
          "init_from={out}/stage1/refiner", "data_dir={out}/stage2_dart_s15_nogate", "data.suite={suite}",
          "data.episodes={train_episodes}", "train.steps={stage2_steps}", "model.use_gate=false",
          "data.action_noise=0.15", "train.seed={seed}", "model.action_beta=0.05"]
    outputs: ["{out}/stage2_dart_s15_beta05_nogate{suffix}/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dart_s15_beta05_nogate, stage2_dart_s15_beta05_nogate_seed1]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # Early gripper shifts drawn as the noisy-expert base makes them (data.errors.early: motion, rynn/refine/errors.py):
  # the motion |d| steps late and the gripper current, where the default form reads the gripper |d| steps ahead
  # of current motion. Over the four DART-0.15 seeds no refiner solved a held-out episode whose base has d <= -2
  # (0 of 24 a seed). DART at 0.15 changed in that alone, on its recording, seeds 0-3:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dart_s15_motion_nogate,eval_ablation_stage2_dart_s15_motion_nogate
  - name: "stage2_dart_s15_motion_nogate{suffix}"
    foreach: [{suffix: [""], seed: [0]}, {suffix: [_seed1], seed: [1]}, {suffix: [_seed2], seed: [2]},
              {suffix: [_seed3], seed: [3]}]
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dart_s15_motion_nogate{suffix}",
          "init_from={out}/stage1/refiner", "data_dir={out}/stage2_dart_s15_nogate", "data.suite={suite}",
          "data.episodes={train_episodes}", "train.steps={stage2_steps}", "model.use_gate=false",
          "data.action_noise=0.15", "train.seed={seed}", "data.errors.early=motion"]
    outputs: ["{out}/stage2_dart_s15_motion_nogate{suffix}/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dart_s15_motion_nogate, stage2_dart_s15_motion_nogate_seed1,
                     stage2_dart_s15_motion_nogate_seed2, stage2_dart_s15_motion_nogate_seed3]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # Seed selection on validation episodes: each of DART-0.15's four seeds on init states 30-39 (no training uses
  # them), and the seed with the most successes there (ties: the lowest) is the recipe's refiner, reported on the
  # held-out 40-49, clean and at level 2, from the evaluations above (benchmarks/select_refiner.py):
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only eval_validation_stage2_dart_s15_nogate,eval_validation_stage2_dart_s15_nogate_seed1,eval_validation_stage2_dart_s15_nogate_seed2,eval_validation_stage2_dart_s15_nogate_seed3,select_stage2_dart_s15_nogate
  - name: "eval_validation_{run}"
    foreach: [{run: [stage2_dart_s15_nogate, stage2_dart_s15_nogate_seed1, stage2_dart_s15_nogate_seed2,
                     stage2_dart_s15_nogate_seed3]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_validation}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/validation_{run}"]
    outputs: ["{out}/eval/validation_{run}/results.json"]
  - name: select_stage2_dart_s15_nogate
    run: [python, benchmarks/select_refiner.py,
          --validation, "{out}/eval/validation_stage2_dart_s15_nogate/results.json,{out}/eval/validation_stage2_dart_s15_nogate_seed1/results.json,{out}/eval/validation_stage2_dart_s15_nogate_seed2/results.json,{out}/eval/validation_stage2_dart_s15_nogate_seed3/results.json",
          --heldout, "{out}/eval/ablation_stage2_dart_s15_nogate/results.json,{out}/eval/ablation_stage2_dart_s15_nogate_seed1/results.json,{out}/eval/ablation_stage2_dart_s15_nogate_seed2/results.json,{out}/eval/ablation_stage2_dart_s15_nogate_seed3/results.json",
          --perturbed, "{out}/eval/stage2_dart_s15_nogate_perturbed/results.json,{out}/eval/stage2_dart_s15_nogate_seed1_perturbed/results.json,{out}/eval/stage2_dart_s15_nogate_seed2_perturbed/results.json,{out}/eval/stage2_dart_s15_nogate_seed3_perturbed/results.json",
          --refiners, "{out}/stage2_dart_s15_nogate/refiner,{out}/stage2_dart_s15_nogate_seed1/refiner,{out}/stage2_dart_s15_nogate_seed2/refiner,{out}/stage2_dart_s15_nogate_seed3/refiner",
          --bare, "{out}/eval/ablation_noisy_expert/results.json", --bare-perturbed,
          "{out}/eval/noisy_expert_perturbed/results.json", --json, "{out}/eval/select_stage2_dart_s15_nogate.json"]
    outputs: ["{out}/eval/select_stage2_dart_s15_nogate.json"]
  # The state window (model.state_window): each nominal action of the window with the state it was taken at, as
  # its difference from the current one, so a base whose motion lags (the early shifts) shows how far the arm
  # moved since. DART at 0.15 changed in that alone, on its recording:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dart_s15_window_nogate,eval_ablation_stage2_dart_s15_window_nogate
  - name: "stage2_dart_s15_window_nogate{suffix}"
    foreach: [{suffix: [""], seed: [0]}, {suffix: [_seed1], seed: [1]}, {suffix: [_seed2], seed: [2]},
              {suffix: [_seed3], seed: [3]}]
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dart_s15_window_nogate{suffix}",
          "init_from={out}/stage1/refiner", "data_dir={out}/stage2_dart_s15_nogate", "data.suite={suite}",
          "data.episodes={train_episodes}", "train.steps={stage2_steps}", "model.use_gate=false",
          "data.action_noise=0.15", "train.seed={seed}", "model.state_window=true"]
    outputs: ["{out}/stage2_dart_s15_window_nogate{suffix}/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dart_s15_window_nogate, stage2_dart_s15_window_nogate_seed1,
                     stage2_dart_s15_window_nogate_seed2, stage2_dart_s15_window_nogate_seed3]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
  # The state window on states whose motion carries the base's errors (section 8's lever after the window's
  # copycat): DAgger's next round driven by the noisy expert through the selected DART-0.15 refiner (seed 1), the
  # state labeller's labels, joined to the expert's own episodes, with the state window:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/refiner-spatial.yaml --only stage2_dagger_window,eval_ablation_stage2_dagger_window
  #   (and the same with _seed1, _seed2, _seed3, on its recording)
  - name: stage2_dagger_window
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger_window", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dagger_window", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "model.use_gate=false", "data.driver=noisy-expert",
          "data.driver_refiner={out}/stage2_dart_s15_nogate_seed1/refiner", "data.aggregate=true",
          "data.labels=state", "model.state_window=true"]
    outputs: ["{out}/stage2_dagger_window/refiner"]
  - name: "stage2_dagger_window_seed{seed}"
    foreach: [{seed: [1, 2, 3]}]
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.refine.train,
          recipes/refiner-stage2.yaml, "out={out}/stage2_dagger_window_seed{seed}", "init_from={out}/stage1/refiner",
          "data_dir={out}/stage2_dagger_window", "data.suite={suite}", "data.episodes={train_episodes}",
          "train.steps={stage2_steps}", "model.use_gate=false", "data.driver=noisy-expert",
          "data.driver_refiner={out}/stage2_dart_s15_nogate_seed1/refiner", "data.aggregate=true",
          "data.labels=state", "model.state_window=true", "train.seed={seed}"]
    outputs: ["{out}/stage2_dagger_window_seed{seed}/refiner"]
  - name: "eval_ablation_{run}"
    foreach: [{run: [stage2_dagger_window, stage2_dagger_window_seed1, stage2_dagger_window_seed2,
                     stage2_dagger_window_seed3]}]
    run: [rynn-eval, --policy, noisy-expert, --refiner, "{out}/{run}/refiner", --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}", --seed, "{eval_seed}",
          --workers, "{workers}", --image-size, "64", --out, "{out}/eval/ablation_{run}"]
    outputs: ["{out}/eval/ablation_{run}/results.json"]
