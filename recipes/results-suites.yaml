# Success per suite of one tiny-recipe model trained on all four suites at once (docs/RESULTS.md, "Every suite"):
# record 40 demos per task of all 40 tasks, build tokenizers on them, train one model, then evaluate it with both
# heads on held-out init states of every suite against the expert and random baselines, and imagine one held-out
# episode per suite.
#   rynn-pipeline recipes/results-suites.yaml                  (about 2 h on 2 CPU cores: the training is 75 min)
#   rynn-pipeline recipes/results-suites.yaml out=runs/suites-small vars.episodes_per_task=2 \
#       vars.tokenizer_overrides=vq_train.steps=30 vars.steps=20 vars.first_heldout=2 vars.heldout_episodes=1
#                                                                     (a subset: every stage, about 9 minutes)
# The results stage splits every evaluation by suite, so each suite gets its own row.
title: "rynn learning results: one model on all four suites"
out: runs/suites
vars:
  episodes_per_task: 40          # expert demos per task: init states 0..39
  image_size: 64
  workers: 2
  tokenizer_config: tokenizers/tiny.yaml
  tokenizer_overrides: "vq_train.steps=1000"
  recipe: recipes/tiny-cpu.yaml
  accelerate_config: recipes/accelerate/cpu.yaml
  steps: 2400
  first_heldout: 40              # first init state never recorded
  heldout_episodes: 3            # per task and head: 30 episodes per suite
  eval_seed: 7
  imagine_init_state: 45
stages:
  - name: record
    run: [rynn-record, --suite, all, --episodes-per-task, "{episodes_per_task}", --image-size, "{image_size}",
          --workers, "{workers}", --out, "{out}/data/all"]
    resume: [--resume]
    outputs: ["{out}/data/all"]
  - name: tokenizers
    run: [rynn-train-tokenizers, build, --config, "{tokenizer_config}", --dataset, "{out}/data/all",
          --out, "{out}/tokenizers", "{tokenizer_overrides}"]
    outputs: ["{out}/tokenizers/vocab.json"]
  - name: pretokenize
    run: [rynn-pretokenize, --dataset, "{out}/data/all", --tokenizers, "{out}/tokenizers",
          --out, "{out}/cache/all", --overwrite]
    outputs: ["{out}/cache/all"]
  - name: train
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=all4,
          "out_dir={out}", "data.datasets=[{out}/data/all]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={steps}", "train.eval_every=100", "train.save_every=250"]
    outputs: ["{out}/all4/checkpoints/last"]
  - name: "eval_{name}"
    foreach: [{name: [expert, random]}]
    run: [rynn-eval, --policy, "{name}", --suite, all,
          --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/{name}"]
    outputs: ["{out}/eval/{name}/results.json"]
  - name: "eval_{head}"
    foreach: [{head: [continuous, discrete]}]
    run: [rynn-eval, --policy, "{out}/all4/checkpoints/last", --mode, "{head}", --suite, all,
          --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --image-size, "{image_size}", --video, "1",
          --out, "{out}/eval/all4_{head}"]
    outputs: ["{out}/eval/all4_{head}/results.json"]
  - name: "imagine_{suite}"
    foreach: [{suite: [spatial, object, goal, long]}]
    run: [rynn-imagine, --checkpoint, "{out}/all4/checkpoints/last", --suite, "{suite}", --task, "0",
          --init-state, "{imagine_init_state}", --horizon, "10", --image-size, "{image_size}",
          --out, "{out}/imagine/all4/{suite}_task0_init{imagine_init_state}"]
    outputs: ["{out}/imagine/all4/{suite}_task0_init{imagine_init_state}/metrics.json"]
  - name: results
    builtin: results
    args:
      out: "{out}"
    outputs: ["{out}/results.md"]
