# The learning results of docs/RESULTS.md: one long tiny-recipe run, the RynnVLA-002 ablations as pairs of shorter
# runs that differ in one switch, suite success against the expert and random baselines, and world-model quality.
#   rynn-pipeline recipes/results.yaml                     (hours on 2 CPU cores: the main run alone is 97.5 min)
#   rynn-pipeline recipes/results.yaml out=runs/results-small vars.tasks=0,1 vars.episodes_per_task=4 \
#       vars.tokenizer_overrides=vq_train.steps=50 vars.main_steps=40 vars.ablation_steps=20 vars.first_heldout=4 \
#       vars.heldout_episodes=2 vars.seen_episodes=1 vars.ablation_episodes=1       (a subset: every stage, minutes)
# Evaluation: "seen" init states 0..9 were recorded for training (held-out split aside); "held-out" ones start at
# `first_heldout`, past every recorded init state. Writes {out}/results.md with every table.
title: "rynn learning results on the {suite} suite"
out: runs/results
vars:
  suite: spatial
  tasks: "0,1,2,3,4,5,6,7,8,9"
  episodes_per_task: 40          # expert demos per task: init states 0..39
  image_size: 64
  workers: 2
  tokenizer_config: tokenizers/tiny.yaml
  tokenizer_overrides: "vq_train.steps=1000"
  recipe: recipes/tiny-cpu.yaml
  accelerate_config: recipes/accelerate/cpu.yaml
  main_steps: 3200
  ablation_steps: 450
  first_heldout: 40              # first init state never recorded
  heldout_episodes: 10           # per task, for the main run and the baselines
  seen_episodes: 10              # per task, init states 0..9
  ablation_episodes: 5           # per task, held-out init states
  eval_seed: 7
  imagine_init_state: 45
stages:
  - name: record
    run: [rynn-record, --suite, "{suite}", --tasks, "{tasks}", --episodes-per-task, "{episodes_per_task}",
          --image-size, "{image_size}",
          --workers, "{workers}", --out, "{out}/data/{suite}"]
    resume: [--resume]
    outputs: ["{out}/data/{suite}"]
  - name: tokenizers
    run: [rynn-train-tokenizers, build, --config, "{tokenizer_config}", --dataset, "{out}/data/{suite}",
          --out, "{out}/tokenizers", "{tokenizer_overrides}"]
    outputs: ["{out}/tokenizers/vocab.json"]
  - name: pretokenize
    run: [rynn-pretokenize, --dataset, "{out}/data/{suite}", --tokenizers, "{out}/tokenizers",
          --out, "{out}/cache/{suite}", --overwrite]
    outputs: ["{out}/cache/{suite}"]
  - name: train_main
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=main,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={main_steps}", "train.eval_every=100", "train.save_every=250"]
    outputs: ["{out}/main/checkpoints/last"]
  - name: train_abl_base
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=abl_base,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={ablation_steps}"]
    outputs: ["{out}/abl_base/checkpoints/last"]
  - name: train_abl_no_mask
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=abl_no_mask,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={ablation_steps}", "model.action_attention=false"]
    outputs: ["{out}/abl_no_mask/checkpoints/last"]
  - name: train_abl_no_wm
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=abl_no_wm,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={ablation_steps}", "data.wm_ratio=0.0"]
    outputs: ["{out}/abl_no_wm/checkpoints/last"]
  - name: train_abl_no_wrist_state
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=abl_no_wrist_state,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={ablation_steps}",
          "model.views=[agentview]", "data.use_state=false"]
    outputs: ["{out}/abl_no_wrist_state/checkpoints/last"]
  - name: train_abl_wm_only
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=abl_wm_only,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={ablation_steps}", "data.wm_ratio=1.0"]
    outputs: ["{out}/abl_wm_only/checkpoints/last"]
  # Evaluations: "{name}" names the folder under {out}/eval; episodes per task from init state "first" on.
  - name: "eval_{name}"
    foreach: [{name: [expert, random], episodes: "{heldout_episodes}", first: "{first_heldout}"}]
    run: [rynn-eval, --policy, "{name}",
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{episodes}", --first-init-state, "{first}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/{name}"]
    outputs: ["{out}/eval/{name}/results.json"]
  - name: "eval_{name}"
    foreach:
      - {name: main_continuous_heldout, run: main, head: continuous, episodes: "{heldout_episodes}", first: "{first_heldout}"}
      - {name: main_continuous_seen, run: main, head: continuous, episodes: "{seen_episodes}", first: "0"}
      - {name: main_discrete_heldout, run: main, head: discrete, episodes: "{heldout_episodes}", first: "{first_heldout}"}
      - {name: main_discrete_seen, run: main, head: discrete, episodes: "{seen_episodes}", first: "0"}
    run: [rynn-eval, --policy, "{out}/{run}/checkpoints/last", --mode, "{head}",
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{episodes}", --first-init-state, "{first}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/{name}"]
    outputs: ["{out}/eval/{name}/results.json"]
  - name: eval_main_continuous_heldout_replan1
    run: [rynn-eval, --policy, "{out}/main/checkpoints/last", --mode, continuous, --policy-option, n_action_steps=1,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/main_continuous_heldout_replan1"]
    outputs: ["{out}/eval/main_continuous_heldout_replan1/results.json"]
  - name: "eval_{name}"
    foreach:
      - {name: abl_base_continuous, run: abl_base, head: continuous, episodes: "{ablation_episodes}", first: "{first_heldout}"}
      - {name: abl_base_discrete, run: abl_base, head: discrete, episodes: "{ablation_episodes}", first: "{first_heldout}"}
      - {name: abl_no_wm_continuous, run: abl_no_wm, head: continuous, episodes: "{ablation_episodes}", first: "{first_heldout}"}
      - {name: abl_no_wm_discrete, run: abl_no_wm, head: discrete, episodes: "{ablation_episodes}", first: "{first_heldout}"}
      - {name: abl_no_wrist_state_continuous, run: abl_no_wrist_state, head: continuous, episodes: "{ablation_episodes}", first: "{first_heldout}"}
      - {name: abl_no_mask_discrete, run: abl_no_mask, head: discrete, episodes: "{ablation_episodes}", first: "{first_heldout}"}
    run: [rynn-eval, --policy, "{out}/{run}/checkpoints/last", --mode, "{head}",
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{episodes}", --first-init-state, "{first}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/{name}"]
    outputs: ["{out}/eval/{name}/results.json"]
  - name: "imagine_{run}_task{task}"
    foreach: [{run: [main, abl_base, abl_wm_only], task: [0, 3, 6, 9]}]
    run: [rynn-imagine, --checkpoint, "{out}/{run}/checkpoints/last", --suite, "{suite}", --task, "{task}",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/{run}/task{task}_init{imagine_init_state}"]
    outputs: ["{out}/imagine/{run}/task{task}_init{imagine_init_state}/metrics.json"]
  # The world-model ablation again at the main run's length: main without world-model samples.
  - name: train_main_no_wm
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=main_no_wm,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={main_steps}", "train.eval_every=100", "train.save_every=250",
          "data.wm_ratio=0.0"]
    outputs: ["{out}/main_no_wm/checkpoints/last"]
  - name: "eval_{name}"
    foreach:
      - {name: main_no_wm_continuous_heldout, run: main_no_wm, head: continuous, episodes: "{ablation_episodes}", first: "{first_heldout}"}
      - {name: main_no_wm_discrete_heldout, run: main_no_wm, head: discrete, episodes: "{ablation_episodes}", first: "{first_heldout}"}
    run: [rynn-eval, --policy, "{out}/{run}/checkpoints/last", --mode, "{head}",
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{episodes}", --first-init-state, "{first}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/{name}"]
    outputs: ["{out}/eval/{name}/results.json"]
  - name: eval_main_continuous_heldout_binarized
    run: [rynn-eval, --policy, "{out}/main/checkpoints/last", --mode, continuous,
          --policy-option, binarize_gripper=true,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/main_continuous_heldout_binarized"]
    outputs: ["{out}/eval/main_continuous_heldout_binarized/results.json"]
  - name: results
    builtin: results
    args:
      out: "{out}"
    outputs: ["{out}/results.md"]
