# The main job (`make demo`): expert demos -> tokenizers -> token cache -> tiny model -> suite success -> imagination.
# Run: rynn-pipeline recipes/demo.yaml [vars.suite=object] [vars.train_steps=100] ...
# Every stage is a console script a user can also run by hand; a re-run skips finished stages.
title: "rynn demo: the tiny recipe on the {suite} suite"
out: runs/demo
vars:
  suite: spatial
  tasks: "0,1,2,3,4,5,6,7,8,9"
  episodes_per_task: 20        # expert demos recorded per task (init states 0..N-1)
  image_size: 64
  workers: 2
  tokenizer_config: tokenizers/tiny.yaml
  tokenizer_overrides: "vq_train.steps=300"
  recipe: recipes/tiny-cpu.yaml
  accelerate_config: recipes/accelerate/cpu.yaml
  train_steps: 450
  eval_episodes: 10            # evaluation uses init states 0..N-1 of every task
  eval_seed: 7
  imagine_task: 0
  imagine_init_state: 3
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
          "data.cache_dir={out}/cache", "train.steps={train_steps}"]
    outputs: ["{out}/tiny/checkpoints/last"]
  - name: eval_continuous
    run: [rynn-eval, --policy, "{out}/tiny/checkpoints/last", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{eval_episodes}", --seed, "{eval_seed}", --workers, "{workers}",
          --image-size, "{image_size}", --video, "1", --out, "{out}/eval/continuous"]
    outputs: ["{out}/eval/continuous/results.json"]
  - name: eval_discrete
    run: [rynn-eval, --policy, "{out}/tiny/checkpoints/last", --mode, discrete, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{eval_episodes}", --seed, "{eval_seed}", --workers, "{workers}",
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
      eval_continuous: "{out}/eval/continuous"
      eval_discrete: "{out}/eval/discrete"
      imagine_dir: "{out}/imagine"
    outputs: ["{out}/report.md"]
