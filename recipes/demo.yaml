# The main job (`make demo`): expert demos -> tokenizers -> token cache -> tiny model -> its continuous head refit
# -> suite success on held-out init states -> imagination.
# Run: rynn-pipeline recipes/demo.yaml [vars.suite=object] [vars.train_steps=100] ...
# Every stage is a console script a user can also run by hand; a re-run skips finished stages.
title: "rynn demo: the tiny recipe on tasks {tasks} of the {suite} suite"
out: runs/demo
vars:
  suite: spatial
  # Three tasks, so that 15 minutes of CPU train a policy that succeeds; on all ten (tasks: "0,1,2,3,4,5,6,7,8,9")
  # the same steps see each frame about a quarter as often: 7 of 100 against 12 of 30 (docs/RESULTS.md section 18).
  tasks: "3,5,9"
  episodes_per_task: 20        # expert demos recorded per task (init states 0..N-1)
  image_size: 64
  workers: 2
  tokenizer_config: tokenizers/tiny.yaml
  tokenizer_overrides: "vq_train.steps=300"
  recipe: recipes/tiny-cpu.yaml
  accelerate_config: recipes/accelerate/cpu.yaml
  train_steps: 900             # the tiny recipe at half width, one sample kind a batch (docs/RESULTS.md sections 6-7)
  refit_steps: 300             # the continuous head refit on the frozen backbone (rynn-refit-head)
  eval_episodes: 10            # evaluation uses init states F..F+N-1 of every task, F = eval_first_init_state
  eval_first_init_state: 20    # held out: the demos use init states 0..episodes_per_task-1
  eval_seed: 7
  imagine_task: 5              # one of the trained tasks, from a held-out init state
  imagine_init_state: 20
  imagine_horizon: 10
stages:
  - name: record
    run: [rynn-record, --suite, "{suite}", --tasks, "{tasks}", --episodes-per-task, "{episodes_per_task}",
          --image-size, "{image_size}", --workers, "{workers}", --out, "{out}/data/{suite}"]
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
  - name: train
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=tiny,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={train_steps}",
          "model.backbone.hidden_size=128", "model.backbone.intermediate_size=344", "data.group_by_kind=true"]
    outputs: ["{out}/tiny/checkpoints/last"]
  - name: refit
    run: [rynn-refit-head, "{out}/tiny/checkpoints/last", --out, "{out}/tiny_refit", --steps, "{refit_steps}"]
    outputs: ["{out}/tiny_refit/head_refit.json"]
  - name: eval_continuous
    run: [rynn-eval, --policy, "{out}/tiny_refit", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{eval_episodes}", --first-init-state, "{eval_first_init_state}",
          --seed, "{eval_seed}", --workers, "{workers}",
          --image-size, "{image_size}", --video, "1", --out, "{out}/eval/continuous"]
    outputs: ["{out}/eval/continuous/results.json"]
  - name: eval_discrete
    run: [rynn-eval, --policy, "{out}/tiny/checkpoints/last", --mode, discrete, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{eval_episodes}", --first-init-state, "{eval_first_init_state}",
          --seed, "{eval_seed}", --workers, "{workers}",
          --image-size, "{image_size}", --video, "1", --out, "{out}/eval/discrete"]
    outputs: ["{out}/eval/discrete/results.json"]
  - name: imagine
    run: [rynn-imagine, --checkpoint, "{out}/tiny/checkpoints/last", --suite, "{suite}", --task, "{imagine_task}",
          --init-state, "{imagine_init_state}", --horizon, "{imagine_horizon}", --out, "{out}/imagine"]
    outputs: ["{out}/imagine"]
  - name: report
    builtin: report
    args:
      out: "{out}"
      train_dir: "{out}/tiny"
      refit_dir: "{out}/tiny_refit"
      eval_continuous: "{out}/eval/continuous"
      eval_discrete: "{out}/eval/discrete"
      imagine_dir: "{out}/imagine"
    outputs: ["{out}/report.md"]
