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
    run: [rynn-tokenizer, build, --config, "{tokenizer_config}", --dataset, "{out}/data/{suite}",
          --out, "{out}/tokenizers", "{tokenizer_overrides}"]
    outputs: ["{out}/tokenizers/vocab.json"]
  - name: pretokenize
    run: [rynn-tokenize, --dataset, "{out}/data/{suite}", --tokenizers, "{out}/tokenizers",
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
  - name: eval_expert
    run: [rynn-eval, --policy, expert,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/expert"]
    outputs: ["{out}/eval/expert/results.json"]
  - name: eval_random
    run: [rynn-eval, --policy, random,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/random"]
    outputs: ["{out}/eval/random/results.json"]
  - name: eval_main_continuous_heldout
    run: [rynn-eval, --policy, "{out}/main/checkpoints/last", --mode, continuous,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/main_continuous_heldout"]
    outputs: ["{out}/eval/main_continuous_heldout/results.json"]
  - name: eval_main_continuous_seen
    run: [rynn-eval, --policy, "{out}/main/checkpoints/last", --mode, continuous,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{seen_episodes}", --first-init-state, "0",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/main_continuous_seen"]
    outputs: ["{out}/eval/main_continuous_seen/results.json"]
  - name: eval_main_discrete_heldout
    run: [rynn-eval, --policy, "{out}/main/checkpoints/last", --mode, discrete,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/main_discrete_heldout"]
    outputs: ["{out}/eval/main_discrete_heldout/results.json"]
  - name: eval_main_discrete_seen
    run: [rynn-eval, --policy, "{out}/main/checkpoints/last", --mode, discrete,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{seen_episodes}", --first-init-state, "0",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/main_discrete_seen"]
    outputs: ["{out}/eval/main_discrete_seen/results.json"]
  - name: eval_main_continuous_heldout_replan1
    run: [rynn-eval, --policy, "{out}/main/checkpoints/last", --mode, continuous, --policy-option, n_action_steps=1,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/main_continuous_heldout_replan1"]
    outputs: ["{out}/eval/main_continuous_heldout_replan1/results.json"]
  - name: eval_abl_base_continuous
    run: [rynn-eval, --policy, "{out}/abl_base/checkpoints/last", --mode, continuous,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/abl_base_continuous"]
    outputs: ["{out}/eval/abl_base_continuous/results.json"]
  - name: eval_abl_base_discrete
    run: [rynn-eval, --policy, "{out}/abl_base/checkpoints/last", --mode, discrete,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/abl_base_discrete"]
    outputs: ["{out}/eval/abl_base_discrete/results.json"]
  - name: eval_abl_no_wm_continuous
    run: [rynn-eval, --policy, "{out}/abl_no_wm/checkpoints/last", --mode, continuous,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/abl_no_wm_continuous"]
    outputs: ["{out}/eval/abl_no_wm_continuous/results.json"]
  - name: eval_abl_no_wm_discrete
    run: [rynn-eval, --policy, "{out}/abl_no_wm/checkpoints/last", --mode, discrete,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/abl_no_wm_discrete"]
    outputs: ["{out}/eval/abl_no_wm_discrete/results.json"]
  - name: eval_abl_no_wrist_state_continuous
    run: [rynn-eval, --policy, "{out}/abl_no_wrist_state/checkpoints/last", --mode, continuous,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/abl_no_wrist_state_continuous"]
    outputs: ["{out}/eval/abl_no_wrist_state_continuous/results.json"]
  - name: eval_abl_no_mask_discrete
    run: [rynn-eval, --policy, "{out}/abl_no_mask/checkpoints/last", --mode, discrete,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{ablation_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/abl_no_mask_discrete"]
    outputs: ["{out}/eval/abl_no_mask_discrete/results.json"]
  - name: imagine_main_task0
    run: [rynn-imagine, --checkpoint, "{out}/main/checkpoints/last", --suite, "{suite}", --task, "0",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/main/task0_init{imagine_init_state}"]
    outputs: ["{out}/imagine/main/task0_init{imagine_init_state}/metrics.json"]
  - name: imagine_main_task3
    run: [rynn-imagine, --checkpoint, "{out}/main/checkpoints/last", --suite, "{suite}", --task, "3",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/main/task3_init{imagine_init_state}"]
    outputs: ["{out}/imagine/main/task3_init{imagine_init_state}/metrics.json"]
  - name: imagine_main_task6
    run: [rynn-imagine, --checkpoint, "{out}/main/checkpoints/last", --suite, "{suite}", --task, "6",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/main/task6_init{imagine_init_state}"]
    outputs: ["{out}/imagine/main/task6_init{imagine_init_state}/metrics.json"]
  - name: imagine_main_task9
    run: [rynn-imagine, --checkpoint, "{out}/main/checkpoints/last", --suite, "{suite}", --task, "9",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/main/task9_init{imagine_init_state}"]
    outputs: ["{out}/imagine/main/task9_init{imagine_init_state}/metrics.json"]
  - name: imagine_abl_base_task0
    run: [rynn-imagine, --checkpoint, "{out}/abl_base/checkpoints/last", --suite, "{suite}", --task, "0",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/abl_base/task0_init{imagine_init_state}"]
    outputs: ["{out}/imagine/abl_base/task0_init{imagine_init_state}/metrics.json"]
  - name: imagine_abl_base_task3
    run: [rynn-imagine, --checkpoint, "{out}/abl_base/checkpoints/last", --suite, "{suite}", --task, "3",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/abl_base/task3_init{imagine_init_state}"]
    outputs: ["{out}/imagine/abl_base/task3_init{imagine_init_state}/metrics.json"]
  - name: imagine_abl_base_task6
    run: [rynn-imagine, --checkpoint, "{out}/abl_base/checkpoints/last", --suite, "{suite}", --task, "6",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/abl_base/task6_init{imagine_init_state}"]
    outputs: ["{out}/imagine/abl_base/task6_init{imagine_init_state}/metrics.json"]
  - name: imagine_abl_base_task9
    run: [rynn-imagine, --checkpoint, "{out}/abl_base/checkpoints/last", --suite, "{suite}", --task, "9",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/abl_base/task9_init{imagine_init_state}"]
    outputs: ["{out}/imagine/abl_base/task9_init{imagine_init_state}/metrics.json"]
  - name: imagine_abl_wm_only_task0
    run: [rynn-imagine, --checkpoint, "{out}/abl_wm_only/checkpoints/last", --suite, "{suite}", --task, "0",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/abl_wm_only/task0_init{imagine_init_state}"]
    outputs: ["{out}/imagine/abl_wm_only/task0_init{imagine_init_state}/metrics.json"]
  - name: imagine_abl_wm_only_task3
    run: [rynn-imagine, --checkpoint, "{out}/abl_wm_only/checkpoints/last", --suite, "{suite}", --task, "3",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/abl_wm_only/task3_init{imagine_init_state}"]
    outputs: ["{out}/imagine/abl_wm_only/task3_init{imagine_init_state}/metrics.json"]
  - name: imagine_abl_wm_only_task6
    run: [rynn-imagine, --checkpoint, "{out}/abl_wm_only/checkpoints/last", --suite, "{suite}", --task, "6",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/abl_wm_only/task6_init{imagine_init_state}"]
    outputs: ["{out}/imagine/abl_wm_only/task6_init{imagine_init_state}/metrics.json"]
  - name: imagine_abl_wm_only_task9
    run: [rynn-imagine, --checkpoint, "{out}/abl_wm_only/checkpoints/last", --suite, "{suite}", --task, "9",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/abl_wm_only/task9_init{imagine_init_state}"]
    outputs: ["{out}/imagine/abl_wm_only/task9_init{imagine_init_state}/metrics.json"]
  # The world-model ablation again at the main run's length: main without world-model samples.
  - name: train_main_no_wm
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=main_no_wm,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={main_steps}", "train.eval_every=100", "train.save_every=250",
          "data.wm_ratio=0.0"]
    outputs: ["{out}/main_no_wm/checkpoints/last"]
  - name: eval_main_no_wm_continuous_heldout
    run: [rynn-eval, --policy, "{out}/main_no_wm/checkpoints/last", --mode, continuous,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/main_no_wm_continuous_heldout"]
    outputs: ["{out}/eval/main_no_wm_continuous_heldout/results.json"]
  - name: eval_main_no_wm_discrete_heldout
    run: [rynn-eval, --policy, "{out}/main_no_wm/checkpoints/last", --mode, discrete,
          --suite, "{suite}", --tasks, "{tasks}",
          --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/main_no_wm_discrete_heldout"]
    outputs: ["{out}/eval/main_no_wm_discrete_heldout/results.json"]
  - name: results
    builtin: results
    args:
      out: "{out}"
    outputs: ["{out}/results.md"]
