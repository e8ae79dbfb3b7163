# The ladder of issue "a policy that succeeds" (docs/RESULTS.md, section 0): levers of the token pipeline measured
# one on top of the other on the spatial suite (v1), at an equal training budget, on held-out init states 40-49.
#   rynn-pipeline recipes/ladder.yaml
#   rynn-pipeline recipes/ladder.yaml --only train_v1,train_v1_img       (the two rungs as parallel processes;
#       run with OMP_NUM_THREADS=1 each, so that they share the 2 cores equally)
# Every rung pins the recipe keys it measures (history, wm_ratio, image_embed), so a later change of the tiny
# recipe's defaults does not change what a rung means.
# Rungs:
#   v1       the v1 suite (no tilt ratchet, reframed camera, gripper start that hides nothing), robust state/action
#            bins, every frame a VLA sample each epoch
#   v1_img   v1 + image tokens that embed their VQ codebook vector and their 2-D grid place
#   h1       v1_img with one frame per view (history 1): a shorter prompt (measured: about 10% more steps)
#   h1_wm    h1 with a smaller world-model share (wm_ratio 0.2 instead of 0.5): more policy samples per step
#   dart, dart_fg, dart_xyz   h1_wm plus DART demos (noise on all six motion dimensions; the second with the
#            foreground-weighted VQ; noise on the translation only)
#   small    h1_wm at half width for the same wall time (more steps)
#   diag_objects   a diagnostic, never a result: h1_wm with every object's position in the state tokens
# h1 and h1_wm share the budget of v1 and v1_img, {steps_h1} steps (about 75 minutes each, side by side on one thread):
#   rynn-pipeline recipes/ladder.yaml --only train_h1,train_h1_wm
title: "rynn ladder on the {suite} suite"
out: runs/ladder
vars:
  suite: spatial
  tasks: "0,1,2,3,4,5,6,7,8,9"
  episodes_per_task: 40          # expert demos per task: init states 0..39
  image_size: 64
  workers: 2
  tokenizer_config: tokenizers/tiny.yaml
  tokenizer_overrides: "vq_train.steps=600"
  recipe: recipes/tiny-cpu.yaml
  accelerate_config: recipes/accelerate/cpu.yaml
  steps: 1100
  steps_h1: 1100
  steps_small: 2000              # the half-width rung's steps: its step takes 0.51x h1_wm's (benchmarks/train_speed.py)
  steps_grouped: 2350            # small with one sample kind per batch: its step takes 0.85x small's (section 7)
  steps_long: 4500               # small_grouped for the epochs lever: about 100 min alone on one core (1.3 s a step)
  steps_short: 3000              # section 13: the shorter main run that leaves room for its refit in about 100 min
  steps_budget: 6000             # section 19: small_dart_xyz_short's run for twice its steps, alone on two threads
  steps_budget_long: 8000        # section 20: the same for 8000 steps, with its refit inside the 2 hours
  steps_budget_16k: 16000        # section 21: the same for 16,000 steps; with its refit 120.0 min (the machine slowed mid-run)
  refit_short_steps: 1000        # section 13: that run's refit
  head_lr_scale: 3.0             # section 13: the continuous head's rate as a multiple of train.lr
  refit_steps: 2000              # the head lever: steps of the continuous head's refit on its frozen backbone
  fg_weight: 4.0                 # VQ lever: extra loss weight of foreground (object) pixels
  shifts: 2                      # augmentation (section 15): shifted encodings of every frame beside the recorded one
  dagger_episodes: 10            # DAgger (section 16): episodes a task the policy drives (init states 0..N-1)
  dart_sigma: 0.2                # DART: noise on the executed motion of the recorded demos (labels stay clean)
  first_heldout: 40
  heldout_episodes: 10
  first_select: 0                # section 25: the head per task is picked on training init states 0-9, apart
  select_episodes: 10            #   from the held-out 40-49
  select_episodes_short: 5       # section 25's cheaper pick: init states 0-4 only, half the selection's episodes
  steps_bf16: 20000              # section 28: bf16 autocast, 1.33x the steps a minute (measured), so 1.25x the steps
  eval_seed: 7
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
  # DART demos as section 5 of docs/RESULTS.md recorded them: noise on the six motion dimensions (rotation too)
  - name: record_dart
    run: [rynn-record, --suite, "{suite}", --tasks, "{tasks}", --episodes-per-task, "{episodes_per_task}",
          --image-size, "{image_size}", --workers, "{workers}", --action-noise, "{dart_sigma}",
          --action-noise-dims, "0,1,2,3,4,5", --out, "{out}/data/{suite}_dart"]
    resume: [--resume]
    outputs: ["{out}/data/{suite}_dart"]
  # The next DART lever (not yet a rung): noise on the translation only, rynn-record's default
  - name: record_dart_xyz
    run: [rynn-record, --suite, "{suite}", --tasks, "{tasks}", --episodes-per-task, "{episodes_per_task}",
          --image-size, "{image_size}", --workers, "{workers}", --action-noise, "{dart_sigma}",
          --out, "{out}/data/{suite}_dart_xyz"]
    resume: [--resume]
    outputs: ["{out}/data/{suite}_dart_xyz"]
  - name: train_v1
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=v1,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={steps}", "train.eval_every=100", "train.save_every=200",
          "model.image_embed.codebook=false", "model.image_embed.pos2d=false", "model.history=2",
          "data.wm_ratio=0.5"]
    outputs: ["{out}/v1/checkpoints/last"]
  - name: train_v1_img
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=v1_img,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={steps}", "train.eval_every=100", "train.save_every=200",
          "model.image_embed.codebook=true", "model.image_embed.pos2d=true", "model.history=2",
          "data.wm_ratio=0.5"]
    outputs: ["{out}/v1_img/checkpoints/last"]
  # The VQ lever: a foreground-weighted reconstruction loss (object pixels weigh 1 + fg_weight).
  - name: tokenizers_fg
    run: [rynn-train-tokenizers, build, --config, "{tokenizer_config}", --dataset, "{out}/data/{suite}",
          --out, "{out}/tokenizers_fg", "{tokenizer_overrides}", "vq_train.fg_weight={fg_weight}"]
    outputs: ["{out}/tokenizers_fg/vocab.json"]
  - name: train_h1
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=h1,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={steps_h1}", "train.eval_every=100", "train.save_every=200",
          "model.history=1", "data.wm_ratio=0.5"]
    outputs: ["{out}/h1/checkpoints/last"]
  - name: train_h1_wm
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=h1_wm,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={steps_h1}", "train.eval_every=100", "train.save_every=200",
          "model.history=1", "data.wm_ratio=0.2"]
    outputs: ["{out}/h1_wm/checkpoints/last"]
  # Recoveries in the demos (DART): h1_wm trained on the clean demos plus demos whose executed motion was noised
  # (labels stay the expert's clean action), with the plain VQ (dart) and the foreground-weighted VQ (dart_fg).
  # The pair runs side by side like the rungs before it:
  #   rynn-pipeline recipes/ladder.yaml --only train_dart,train_dart_fg
  - name: "train_{name}"
    foreach: [{name: [dart], tok: [tokenizers], cache: [cache]}, {name: [dart_fg], tok: [tokenizers_fg], cache: [cache_fg]}]
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", "name={name}",
          "out_dir={out}", "data.datasets=[{out}/data/{suite},{out}/data/{suite}_dart]", "data.tokenizers={out}/{tok}",
          "data.cache_dir={out}/{cache}", "train.steps={steps_h1}", "train.eval_every=100", "train.save_every=200",
          "model.history=1", "data.wm_ratio=0.2"]
    outputs: ["{out}/{name}/checkpoints/last"]
  # Section 6: two more levers on top of h1_wm, side by side like the pairs before them:
  #   dart_xyz  h1_wm trained on the clean demos plus DART demos noised on the translation only (record_dart_xyz)
  #   small     h1_wm at half width (hidden 256 -> 128), {steps_small} steps: the same wall time as h1_wm's 1100
  #             steps, so the lever is more samples seen for the same minutes
  #   rynn-pipeline recipes/ladder.yaml --only train_dart_xyz,train_small
  - name: train_dart_xyz
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=dart_xyz,
          "out_dir={out}", "data.datasets=[{out}/data/{suite},{out}/data/{suite}_dart_xyz]",
          "data.tokenizers={out}/tokenizers", "data.cache_dir={out}/cache", "train.steps={steps_h1}",
          "train.eval_every=100", "train.save_every=200", "model.history=1", "data.wm_ratio=0.2"]
    outputs: ["{out}/dart_xyz/checkpoints/last"]
  - name: train_small
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=small,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={steps_small}", "train.eval_every=200", "train.save_every=200",
          "model.history=1", "data.wm_ratio=0.2", "model.backbone.hidden_size=128",
          "model.backbone.intermediate_size=344"]
    outputs: ["{out}/small/checkpoints/last"]
  # Section 7: on top of small, batches of one sample kind (data.group_by_kind): a policy batch is padded to the
  # policy prompt, not to a world-model sample, and the continuous head runs on policy samples only, so the same
  # wall time holds {steps_grouped} steps
  #   rynn-pipeline recipes/ladder.yaml --only train_small_grouped
  - name: train_small_grouped
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=small_grouped,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={steps_grouped}", "train.eval_every=200",
          "train.save_every=200", "model.history=1", "data.wm_ratio=0.2", "model.backbone.hidden_size=128",
          "model.backbone.intermediate_size=344", "data.group_by_kind=true"]
    outputs: ["{out}/small_grouped/checkpoints/last"]
  # and on top of small_grouped, state and action tokens that also embed the value of their bin
  # (model.value_embed.enabled): the same steps (the value terms cost no measurable time)
  #   rynn-pipeline recipes/ladder.yaml --only train_small_value
  - name: train_small_value
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=small_value,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={steps_grouped}", "train.eval_every=200",
          "train.save_every=200", "model.history=1", "data.wm_ratio=0.2", "model.backbone.hidden_size=128",
          "model.backbone.intermediate_size=344", "data.group_by_kind=true", "model.value_embed.enabled=true"]
    outputs: ["{out}/small_value/checkpoints/last"]
  # Section 10, the epochs lever: small_grouped's configuration for {steps_long} steps (about 5 epochs of the
  # training split against 2.8), the final configuration's budget of at most 2 hours
  #   rynn-pipeline recipes/ladder.yaml --only train_small_long
  - name: train_small_long
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=small_long,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={steps_long}", "train.eval_every=250",
          "train.save_every=250", "model.history=1", "data.wm_ratio=0.2", "model.backbone.hidden_size=128",
          "model.backbone.intermediate_size=344", "data.group_by_kind=true"]
    outputs: ["{out}/small_long/checkpoints/last"]
  # Section 11, recoveries at the epochs budget: small_long plus the translation-only DART demos (record_dart_xyz),
  # the same {steps_long} steps, so the clean frames are seen about twice and the DART frames once or twice
  #   rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz
  - name: train_small_dart_xyz
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=small_dart_xyz,
          "out_dir={out}", "data.datasets=[{out}/data/{suite},{out}/data/{suite}_dart_xyz]",
          "data.tokenizers={out}/tokenizers", "data.cache_dir={out}/cache", "train.steps={steps_long}",
          "train.eval_every=250", "train.save_every=250", "model.history=1", "data.wm_ratio=0.2",
          "model.backbone.hidden_size=128", "model.backbone.intermediate_size=344", "data.group_by_kind=true"]
    outputs: ["{out}/small_dart_xyz/checkpoints/last"]
  # Lever 6, a diagnostic and never a result: h1_wm with every object's position appended to the state tokens
  # (rynn-record --object-state; the bins refitted on that state, the VQ and text model the ladder's). If it does
  # not approach the state-based MLP's 94%, the model or the training is at fault too, not only perception.
  #   rynn-pipeline recipes/ladder.yaml --only record_objects,tokenizers_objects,train_diag_objects
  - name: record_objects
    run: [rynn-record, --suite, "{suite}", --tasks, "{tasks}", --episodes-per-task, "{episodes_per_task}",
          --image-size, "{image_size}", --workers, "{workers}", --object-state, --out, "{out}/data/{suite}_objects"]
    resume: [--resume]
    outputs: ["{out}/data/{suite}_objects"]
  - name: tokenizers_objects
    run: [rynn-train-tokenizers, refit, --tokenizers, "{out}/tokenizers", --dataset, "{out}/data/{suite}_objects",
          --out, "{out}/tokenizers_objects"]
    outputs: ["{out}/tokenizers_objects/vocab.json"]
  - name: train_diag_objects
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}", name=diag_objects,
          "out_dir={out}", "data.datasets=[{out}/data/{suite}_objects]", "data.tokenizers={out}/tokenizers_objects",
          "data.cache_dir={out}/cache_objects", "train.steps={steps_h1}", "train.eval_every=100",
          "train.save_every=200", "model.history=1", "data.wm_ratio=0.2"]
    outputs: ["{out}/diag_objects/checkpoints/last"]
  - name: "eval_{name}"
    foreach: [{name: [expert, random]}]
    run: [rynn-eval, --policy, "{name}", --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}",
          --image-size, "{image_size}", --out, "{out}/eval/{name}"]
    outputs: ["{out}/eval/{name}/results.json"]
  - name: "eval_{run}_{mode}"
    foreach: [{run: [v1, v1_img, h1, h1_wm, dart, dart_fg, dart_xyz, small, diag_objects, small_grouped, small_value,
                    small_long, small_dart_xyz],
               mode: [continuous, discrete]}]
    run: [rynn-eval, --policy, "{out}/{run}/checkpoints/last", --mode, "{mode}", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/{run}_{mode}"]
    outputs: ["{out}/eval/{run}_{mode}/results.json"]
  # Steps executed per chunk (the suite-fault lever "coarse control"): the best rung re-planning after every step
  # instead of executing the whole K = 5 chunk open loop.
  - name: eval_h1_wm_replan1
    run: [rynn-eval, --policy, "{out}/h1_wm/checkpoints/last", --mode, continuous, --policy-option,
          n_action_steps=1, --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}",
          --out, "{out}/eval/h1_wm_replan1"]
    outputs: ["{out}/eval/h1_wm_replan1/results.json"]
  # Section 11, the precision lever on the 2-hour run: small_long re-planning after every 1 and 2 steps of its
  # K = 5 chunk
  - name: "eval_small_long_replan{n}"
    foreach: [{n: [1, 2]}]
    run: [rynn-eval, --policy, "{out}/small_long/checkpoints/last", --mode, continuous, --policy-option,
          "n_action_steps={n}", --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}",
          --out, "{out}/eval/small_long_replan{n}"]
    outputs: ["{out}/eval/small_long_replan{n}/results.json"]
  # Section 12, the head lever: small_dart_xyz's continuous head refit on its frozen backbone (rynn-refit-head;
  # the same command resumes an interrupted refit), then evaluated like every rung
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/ladder.yaml --only refit_small_dart_xyz,eval_small_dart_xyz_refit_continuous
  - name: refit_small_dart_xyz
    run: [rynn-refit-head, "{out}/small_dart_xyz/checkpoints/last", --out, "{out}/small_dart_xyz_refit",
          --steps, "{refit_steps}"]
    outputs: ["{out}/small_dart_xyz_refit/head_refit.json"]
  - name: eval_small_dart_xyz_refit_continuous
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_refit", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_refit_continuous"]
    outputs: ["{out}/eval/small_dart_xyz_refit_continuous/results.json"]
  # and the refit head re-planning after every 2 steps of its K = 5 chunk (the precision lever on top)
  - name: eval_small_dart_xyz_refit_replan2
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_refit", --mode, continuous, --policy-option, n_action_steps=2,
          --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state,
          "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}",
          --out, "{out}/eval/small_dart_xyz_refit_replan2"]
    outputs: ["{out}/eval/small_dart_xyz_refit_replan2/results.json"]
  # the refit continued for 1000 more steps from its own head (is the head lever converged?)
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only refit2_small_dart_xyz,eval_small_dart_xyz_refit2_continuous
  - name: refit2_small_dart_xyz
    run: [rynn-refit-head, "{out}/small_dart_xyz_refit", --out, "{out}/small_dart_xyz_refit2", --steps, "1000"]
    outputs: ["{out}/small_dart_xyz_refit2/head_refit.json"]
  - name: eval_small_dart_xyz_refit2_continuous
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_refit2", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_refit2_continuous"]
    outputs: ["{out}/eval/small_dart_xyz_refit2_continuous/results.json"]
  # Section 13, the head lever inside the 2-hour budget, two ways, each against LeRobot ACT at about 100 minutes:
  #   small_dart_xyz_headlr   small_dart_xyz whose continuous head learns at head_lr_scale x the rate (no refit)
  #   small_dart_xyz_short    small_dart_xyz for steps_short steps, then refit for refit_short_steps (about 100
  #                           minutes together)
  # The two trainings run side by side, one thread each, after the DART demos' code cache is built once:
  #   rynn-pretokenize --dataset runs/ladder/data/spatial_dart_xyz --tokenizers runs/ladder/tokenizers \
  #       --out runs/ladder/cache/spatial_dart_xyz
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_headlr &
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_short,refit_small_dart_xyz_short &
  # Section 14 adds small_dart_xyz_short_wm0, RynnVLA-002's own ablation at this budget: the policy alone
  # (wm_ratio 0), every item a policy sample, against the unified model's 0.2:
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_short_wm0
  - name: "train_small_dart_xyz_{lever}"
    foreach: [{lever: [headlr], steps: ["{steps_long}"], scale: ["{head_lr_scale}"], wm: ["0.2"]},
              {lever: [short], steps: ["{steps_short}"], scale: ["1.0"], wm: ["0.2"]},
              {lever: [short_wm0], steps: ["{steps_short}"], scale: ["1.0"], wm: ["0.0"]},
              {lever: [budget], steps: ["{steps_budget}"], scale: ["1.0"], wm: ["0.2"]},
              {lever: [budget_long], steps: ["{steps_budget_long}"], scale: ["1.0"], wm: ["0.2"]},
              {lever: [budget_16k], steps: ["{steps_budget_16k}"], scale: ["1.0"], wm: ["0.2"]}]
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}",
          "name=small_dart_xyz_{lever}", "out_dir={out}", "data.datasets=[{out}/data/{suite},{out}/data/{suite}_dart_xyz]",
          "data.tokenizers={out}/tokenizers", "data.cache_dir={out}/cache", "train.steps={steps}",
          "train.eval_every=250", "train.save_every=250", "model.history=1", "data.wm_ratio={wm}",
          "model.backbone.hidden_size=128", "model.backbone.intermediate_size=344", "data.group_by_kind=true",
          "train.head_lr_scale={scale}"]
    outputs: ["{out}/small_dart_xyz_{lever}/checkpoints/last"]
  - name: refit_small_dart_xyz_short
    run: [rynn-refit-head, "{out}/small_dart_xyz_short/checkpoints/last", --out, "{out}/small_dart_xyz_short_refit",
          --steps, "{refit_short_steps}"]
    outputs: ["{out}/small_dart_xyz_short_refit/head_refit.json"]
  - name: "eval_{run}_continuous"
    foreach: [{run: [small_dart_xyz_headlr, small_dart_xyz_short, small_dart_xyz_short_wm0, small_dart_xyz_budget,
                     small_dart_xyz_budget_long, small_dart_xyz_budget_16k]}]
    run: [rynn-eval, --policy, "{out}/{run}/checkpoints/last", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/{run}_continuous"]
    outputs: ["{out}/eval/{run}_continuous/results.json"]
  # their discrete heads (parallel decoding), on the same 100 episodes
  - name: "eval_{run}_discrete"
    foreach: [{run: [small_dart_xyz_headlr, small_dart_xyz_short, small_dart_xyz_short_wm0, small_dart_xyz_budget,
                     small_dart_xyz_budget_long, small_dart_xyz_budget_16k]}]
    run: [rynn-eval, --policy, "{out}/{run}/checkpoints/last", --mode, discrete, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/{run}_discrete"]
    outputs: ["{out}/eval/{run}_discrete/results.json"]
  # Section 14, the head lever inside the budget on MuJoCo 4.1.0's DART demos: small_dart_xyz_short (re-run on
  # them) refit for section 12's {refit_steps} steps, not section 13's {refit_short_steps}: 3000 steps of the main run
  # plus the extraction and 2000 refit steps took 42.2 + 58.2 = 100.4 min with the other core busy (section 14).
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_short,refit_small_dart_xyz_short_full
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_short_refit_full_continuous
  - name: refit_small_dart_xyz_short_full
    run: [rynn-refit-head, "{out}/small_dart_xyz_short/checkpoints/last", --out,
          "{out}/small_dart_xyz_short_refit_full", --steps, "{refit_steps}"]
    outputs: ["{out}/small_dart_xyz_short_refit_full/head_refit.json"]
  # Section 19, the 2-hour budget spent alone: sections 14-17 ran one thread each beside other work, so their rungs
  # used a fraction of the machine. small_dart_xyz_budget is small_dart_xyz_short for {steps_budget} steps and its
  # {refit_steps}-step refit, each alone on both cores (OMP_NUM_THREADS=2):
  #   rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_budget,refit_small_dart_xyz_budget
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_refit_continuous,eval_small_dart_xyz_budget_discrete
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_continuous      (its head before the refit)
  # Section 20's control runs the same refit of the 8000-step backbone (small_dart_xyz_budget_long, below):
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only refit_small_dart_xyz_budget_long
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_long_refit_continuous
  # Section 21 spends the rest of the 2 hours on the steps: small_dart_xyz_budget_16k, {steps_budget_16k} steps, and
  # the same refit, each alone on both cores:
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_budget_16k,refit_small_dart_xyz_budget_16k
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_refit_continuous,eval_small_dart_xyz_budget_16k_discrete
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_continuous      (its joint head, before the refit)
  # Section 22, one model per suite: the same chain with the suite as a variable and a folder of its own (object
  # here; goal and long the same way). The data stages run side by side as in section 19:
  #   rynn-pipeline recipes/ladder.yaml --only record out=runs/ladder_object vars.suite=object
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/ladder.yaml --only tokenizers out=runs/ladder_object vars.suite=object &
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/ladder.yaml --only record_dart_xyz out=runs/ladder_object \
  #       vars.suite=object vars.workers=1 &
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/ladder.yaml --only pretokenize out=runs/ladder_object vars.suite=object &
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/ladder.yaml --only pretokenize_dart_xyz out=runs/ladder_object \
  #       vars.suite=object &
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_budget_16k \
  #       out=runs/ladder_object vars.suite=object
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_continuous,eval_small_dart_xyz_budget_16k_discrete \
  #       out=runs/ladder_object vars.suite=object
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only refit_small_dart_xyz_budget_16k \
  #       out=runs/ladder_object vars.suite=object
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_refit_continuous,eval_expert \
  #       out=runs/ladder_object vars.suite=object
  - name: "refit_{run}"
    foreach: [{run: [small_dart_xyz_budget, small_dart_xyz_budget_long, small_dart_xyz_budget_16k]}]
    run: [rynn-refit-head, "{out}/{run}/checkpoints/last", --out, "{out}/{run}_refit", --steps, "{refit_steps}"]
    outputs: ["{out}/{run}_refit/head_refit.json"]
  # the refit heads of sections 13, 14, 19, 20 and 21: a refit's folder is the policy
  - name: "eval_{run}_continuous"
    foreach: [{run: [small_dart_xyz_short_refit, small_dart_xyz_short_refit_full, small_dart_xyz_budget_refit,
                     small_dart_xyz_budget_long_refit, small_dart_xyz_budget_16k_refit]}]
    run: [rynn-eval, --policy, "{out}/{run}", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/{run}_continuous"]
    outputs: ["{out}/eval/{run}_continuous/results.json"]
  # Section 20, the continuous head's form at evaluation: section 19's refit head with z and the gripper (dims 2, 6)
  # from the discrete head of the same backbone (`--mode hybrid`), and with z alone from it:
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_refit_hybrid,eval_small_dart_xyz_budget_refit_hybrid_z
  - name: "eval_small_dart_xyz_budget_refit_{hybrid}"
    foreach: [{hybrid: [hybrid], dims: ["[2,6]"]}, {hybrid: [hybrid_z], dims: ["[2]"]}]
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_refit", --mode, hybrid, --policy-option,
          "discrete_dims={dims}", --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}",
          --out, "{out}/eval/small_dart_xyz_budget_refit_{hybrid}"]
    outputs: ["{out}/eval/small_dart_xyz_budget_refit_{hybrid}/results.json"]
  # Section 20, the continuous head's form in training: section 19's refit, with z classified into the head's bins
  # (--binned-dims 2; the rest of the head regressed as before), of section 19's backbone and of the 8000-step
  # small_dart_xyz_budget_long (train_small_dart_xyz_budget_long above), each alone on both cores:
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only refit_small_dart_xyz_budget_binz
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_binz_continuous
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_budget_long,refit_small_dart_xyz_budget_long_binz
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_long_binz_continuous,eval_small_dart_xyz_budget_long_discrete
  - name: "refit_{run}_binz"
    foreach: [{run: [small_dart_xyz_budget, small_dart_xyz_budget_long]}]
    run: [rynn-refit-head, "{out}/{run}/checkpoints/last", --out, "{out}/{run}_binz", --steps, "{refit_steps}",
          --binned-dims, "2"]
    outputs: ["{out}/{run}_binz/head_refit.json"]
  - name: "eval_{run}_binz_continuous"
    foreach: [{run: [small_dart_xyz_budget, small_dart_xyz_budget_long]}]
    run: [rynn-eval, --policy, "{out}/{run}_binz", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/{run}_binz_continuous"]
    outputs: ["{out}/eval/{run}_binz_continuous/results.json"]
  # Section 15, augmentation that survives tokenisation (the issue's lever 3): small_dart_xyz_short_refit_full's
  # configuration, trained on {shifts} shifted encodings of every episode's frames beside the recorded ones (one
  # random shift of up to 4 px an episode and variant, as DrQ's random shift; rynn/data/cache.py), so an epoch is
  # {shifts} + 1 times as long at the same steps. The refit extracts the recorded frames only, as before.
  # As run for section 15 (the caches 7.1 + 13.7 min, the main run 58.3 min on one thread, the refit on two):
  #   rynn-pipeline recipes/ladder.yaml --only pretokenize_shift_spatial,pretokenize_shift_spatial_dart_xyz
  #   OMP_NUM_THREADS=1 rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_short_shift
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only refit_small_dart_xyz_short_shift
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_short_shift_refit_continuous
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_short_shift_discrete vars.workers=1
  - name: "pretokenize_shift_{data}"
    foreach: [{data: [spatial, spatial_dart_xyz]}]  # the ladder's two datasets (the ladder is spatial's)
    run: [rynn-pretokenize, --dataset, "{out}/data/{data}", --tokenizers, "{out}/tokenizers",
          --out, "{out}/cache_shift/{data}", --shifts, "{shifts}", --seed, "0"]
    outputs: ["{out}/cache_shift/{data}"]
  - name: train_small_dart_xyz_short_shift
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}",
          "name=small_dart_xyz_short_shift", "out_dir={out}", "data.datasets=[{out}/data/{suite},{out}/data/{suite}_dart_xyz]",
          "data.tokenizers={out}/tokenizers", "data.cache_dir={out}/cache_shift", "data.shifts={shifts}",
          "train.steps={steps_short}", "train.eval_every=250", "train.save_every=250", "model.history=1",
          "data.wm_ratio=0.2", "model.backbone.hidden_size=128", "model.backbone.intermediate_size=344",
          "data.group_by_kind=true", "train.head_lr_scale=1.0"]
    outputs: ["{out}/small_dart_xyz_short_shift/checkpoints/last"]
  - name: refit_small_dart_xyz_short_shift
    run: [rynn-refit-head, "{out}/small_dart_xyz_short_shift/checkpoints/last", --out,
          "{out}/small_dart_xyz_short_shift_refit", --steps, "{refit_steps}"]
    outputs: ["{out}/small_dart_xyz_short_shift_refit/head_refit.json"]
  - name: eval_small_dart_xyz_short_shift_refit_continuous
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_short_shift_refit", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_short_shift_refit_continuous"]
    outputs: ["{out}/eval/small_dart_xyz_short_shift_refit_continuous/results.json"]
  - name: eval_small_dart_xyz_short_shift_discrete
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_short_shift/checkpoints/last", --mode, discrete, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_short_shift_discrete"]
    outputs: ["{out}/eval/small_dart_xyz_short_shift_discrete/results.json"]
  # Section 16, DAgger for the policy: the 46-of-100 policy (small_dart_xyz_short_refit_full, continuous head) drives
  # {dagger_episodes} episodes a task (init states 0..{dagger_episodes}-1, training ones) and the expert labels every
  # state it reaches (rynn-record --driver; failed episodes are kept). The head is then refit as
  # refit_small_dart_xyz_short_full was, from the same 3000-step checkpoint, with those samples added to its
  # training split (rynn-refit-head --extra-datasets, which tokenises them into the run's cache_dir first): the one
  # lever against small_dart_xyz_short_refit_full.
  #   rynn-pipeline recipes/ladder.yaml --only record_dagger vars.workers=2
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only refit_small_dart_xyz_short_dagger
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_short_dagger_continuous
  - name: record_dagger
    run: [rynn-record, --suite, "{suite}", --tasks, "{tasks}", --episodes-per-task, "{dagger_episodes}",
          --image-size, "{image_size}", --workers, "{workers}", --driver, "{out}/small_dart_xyz_short_refit_full",
          --driver-mode, continuous, --out, "{out}/data/{suite}_dagger"]
    resume: [--resume]
    outputs: ["{out}/data/{suite}_dagger"]
  - name: refit_small_dart_xyz_short_dagger
    run: [rynn-refit-head, "{out}/small_dart_xyz_short/checkpoints/last", --out,
          "{out}/small_dart_xyz_short_dagger", --steps, "{refit_steps}", --extra-datasets, "{out}/data/{suite}_dagger"]
    outputs: ["{out}/small_dart_xyz_short_dagger/head_refit.json"]
  - name: eval_small_dart_xyz_short_dagger_continuous
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_short_dagger", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_short_dagger_continuous"]
    outputs: ["{out}/eval/small_dart_xyz_short_dagger_continuous/results.json"]
  # The same with corrective labels (rynn-record --driver-labels corrective): on the policy's states the scripted
  # expert's plan rises to its travel height before every approach (27% of the record_dagger labels are an
  # open-gripper rise, which the demos never hold); the corrective expert approaches sideways from where the gripper
  # is. The one lever against small_dart_xyz_short_dagger:
  #   rynn-pipeline recipes/ladder.yaml --only record_dagger_corrective vars.workers=2
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only refit_small_dart_xyz_short_dagger_corrective
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_short_dagger_corrective_continuous vars.workers=2
  - name: record_dagger_corrective
    run: [rynn-record, --suite, "{suite}", --tasks, "{tasks}", --episodes-per-task, "{dagger_episodes}",
          --image-size, "{image_size}", --workers, "{workers}", --driver, "{out}/small_dart_xyz_short_refit_full",
          --driver-mode, continuous, --driver-labels, corrective, --out, "{out}/data/{suite}_dagger_corrective"]
    resume: [--resume]
    outputs: ["{out}/data/{suite}_dagger_corrective"]
  - name: refit_small_dart_xyz_short_dagger_corrective
    run: [rynn-refit-head, "{out}/small_dart_xyz_short/checkpoints/last", --out,
          "{out}/small_dart_xyz_short_dagger_corrective", --steps, "{refit_steps}", --extra-datasets,
          "{out}/data/{suite}_dagger_corrective"]
    outputs: ["{out}/small_dart_xyz_short_dagger_corrective/head_refit.json"]
  - name: eval_small_dart_xyz_short_dagger_corrective_continuous
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_short_dagger_corrective", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out,
          "{out}/eval/small_dart_xyz_short_dagger_corrective_continuous"]
    outputs: ["{out}/eval/small_dart_xyz_short_dagger_corrective_continuous/results.json"]
  # Section 16's probe data: the object-state recording with 50 episodes a task, so that init states 40-49 (never
  # trained on) test benchmarks/locate_probe.py:
  #   rynn-pipeline recipes/ladder.yaml --only record_objects50
  #   python benchmarks/locate_probe.py runs/ladder/small_dart_xyz_short_refit_full runs/ladder/data/spatial_objects50 --test-from 40
  - name: record_objects50
    run: [rynn-record, --suite, "{suite}", --tasks, "{tasks}", --episodes-per-task, "50", --image-size, "{image_size}",
          --workers, "{workers}", --object-state, --out, "{out}/data/{suite}_objects50"]
    resume: [--resume]
    outputs: ["{out}/data/{suite}_objects50"]
  # Section 17, DAgger with labels read from the state (rynn-record --driver-labels state,
  # rynn/sim/experts/state_labels.py): the scripted expert, plan or corrective, keeps its phase in memory, so where
  # the policy grasped the block by itself it labels an open gripper (75% of record_dagger's held-block frames). The
  # state labeller carries a held block. The same driven states as record_dagger's; the one lever against
  # small_dart_xyz_short_dagger_corrective:
  #   rynn-pipeline recipes/ladder.yaml --only record_dagger_state vars.workers=2
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only refit_small_dart_xyz_short_dagger_state
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_short_dagger_state_continuous vars.workers=2
  - name: record_dagger_state
    run: [rynn-record, --suite, "{suite}", --tasks, "{tasks}", --episodes-per-task, "{dagger_episodes}",
          --image-size, "{image_size}", --workers, "{workers}", --driver, "{out}/small_dart_xyz_short_refit_full",
          --driver-mode, continuous, --driver-labels, state, --out, "{out}/data/{suite}_dagger_state"]
    resume: [--resume]
    outputs: ["{out}/data/{suite}_dagger_state"]
  - name: refit_small_dart_xyz_short_dagger_state
    run: [rynn-refit-head, "{out}/small_dart_xyz_short/checkpoints/last", --out,
          "{out}/small_dart_xyz_short_dagger_state", --steps, "{refit_steps}", --extra-datasets,
          "{out}/data/{suite}_dagger_state"]
    outputs: ["{out}/small_dart_xyz_short_dagger_state/head_refit.json"]
  - name: eval_small_dart_xyz_short_dagger_state_continuous
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_short_dagger_state", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out,
          "{out}/eval/small_dart_xyz_short_dagger_state_continuous"]
    outputs: ["{out}/eval/small_dart_xyz_short_dagger_state_continuous/results.json"]
  # The same state-labelled samples, only each driven episode's first 40 frames (rynn-refit-head
  # --extra-first-frames: the approach, the first grasp and the lift, not the retries of a failed episode, which
  # hold 76% of the driven frames). The one lever against small_dart_xyz_short_dagger_state:
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only refit_small_dart_xyz_short_dagger_state_first40
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_short_dagger_state_first40_continuous vars.workers=2
  - name: refit_small_dart_xyz_short_dagger_state_first40
    run: [rynn-refit-head, "{out}/small_dart_xyz_short/checkpoints/last", --out,
          "{out}/small_dart_xyz_short_dagger_state_first40", --steps, "{refit_steps}", --extra-datasets,
          "{out}/data/{suite}_dagger_state", --extra-first-frames, "40"]
    outputs: ["{out}/small_dart_xyz_short_dagger_state_first40/head_refit.json"]
  - name: eval_small_dart_xyz_short_dagger_state_first40_continuous
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_short_dagger_state_first40", --mode, continuous, --suite,
          "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out,
          "{out}/eval/small_dart_xyz_short_dagger_state_first40_continuous"]
    outputs: ["{out}/eval/small_dart_xyz_short_dagger_state_first40_continuous/results.json"]
  # The DART-xyz demos' code cache, which every *_dart_xyz rung reads (sections 11-21 built it with this command by
  # hand; a training builds a missing cache itself, this stage lets it run beside `pretokenize`). It stands last,
  # not beside `record_dart_xyz`: a stage's fingerprint chains through every command above it, so a stage inserted
  # higher up would make every finished stage below it run again.
  - name: pretokenize_dart_xyz
    run: [rynn-pretokenize, --dataset, "{out}/data/{suite}_dart_xyz", --tokenizers, "{out}/tokenizers",
          --out, "{out}/cache/{suite}_dart_xyz", --overwrite]
    outputs: ["{out}/cache/{suite}_dart_xyz"]
  # Section 23, the goal suite: which action dimensions its 16k refit head loses, each set taken from the discrete
  # head of the same backbone (`--mode hybrid`): the gripper alone (dim 6), section 20's z and gripper (2, 6), and
  # the rotation with the gripper (3-6), and the wrist's yaw alone (5). Also last, for the same reason as above:
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_refit_hybrid_grip,\
  #       eval_small_dart_xyz_budget_16k_refit_hybrid,eval_small_dart_xyz_budget_16k_refit_hybrid_rotgrip,\
  #       eval_small_dart_xyz_budget_16k_refit_hybrid_yaw out=runs/ladder_goal vars.suite=goal
  - name: "eval_small_dart_xyz_budget_16k_refit_{hybrid}"
    foreach: [{hybrid: [hybrid_grip], dims: ["[6]"]}, {hybrid: [hybrid], dims: ["[2,6]"]},
              {hybrid: [hybrid_rotgrip], dims: ["[3,4,5,6]"]}, {hybrid: [hybrid_yaw], dims: ["[5]"]}]
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_refit", --mode, hybrid, --policy-option,
          "discrete_dims={dims}", --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}",
          --out, "{out}/eval/small_dart_xyz_budget_16k_refit_{hybrid}"]
    outputs: ["{out}/eval/small_dart_xyz_budget_16k_refit_{hybrid}/results.json"]
  # Section 25, a head per task: both heads of the 16k refit run on training init states {first_select}.. (under
  # {out}/select, apart from the held-out table), rynn-pick-heads keeps each task's better head, and the pick is
  # evaluated on the held-out init states. Last, for the same reason as above:
  #   rynn-pipeline recipes/ladder.yaml --only select_small_dart_xyz_budget_16k_refit_continuous,\
  #       select_small_dart_xyz_budget_16k_refit_discrete,pick_heads_small_dart_xyz_budget_16k_refit,\
  #       eval_small_dart_xyz_budget_16k_refit_picked out=runs/ladder_goal vars.suite=goal
  - name: "select_small_dart_xyz_budget_16k_refit_{mode}"
    foreach: [{mode: [continuous, discrete]}]
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_refit", --mode, "{mode}", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{select_episodes}", --first-init-state, "{first_select}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/select/small_dart_xyz_budget_16k_refit_{mode}"]
    outputs: ["{out}/select/small_dart_xyz_budget_16k_refit_{mode}/results.json"]
  - name: pick_heads_small_dart_xyz_budget_16k_refit
    run: [rynn-pick-heads, "{out}/select/small_dart_xyz_budget_16k_refit_continuous",
          "{out}/select/small_dart_xyz_budget_16k_refit_discrete", --out,
          "{out}/select/small_dart_xyz_budget_16k_refit_picked.json"]
    outputs: ["{out}/select/small_dart_xyz_budget_16k_refit_picked.json"]
  - name: eval_small_dart_xyz_budget_16k_refit_picked
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_refit", --mode, continuous, --policy-option,
          "task_modes={out}/select/small_dart_xyz_budget_16k_refit_picked.json", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_budget_16k_refit_picked"]
    outputs: ["{out}/eval/small_dart_xyz_budget_16k_refit_picked/results.json"]
  # Section 26, the long suite's passes against its recoveries: small_dart_xyz_budget_16k's run on the clean demos
  # alone (no DART frames, so 16,000 steps see each frame about 2.9x as often), its two heads on the same held-out
  # episodes. Last, for the same reason as above:
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only train_small_clean_budget_16k out=runs/ladder_long \
  #       vars.suite=long
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_clean_budget_16k_continuous,eval_small_clean_budget_16k_discrete \
  #       out=runs/ladder_long vars.suite=long
  - name: train_small_clean_budget_16k
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}",
          "name=small_clean_budget_16k", "out_dir={out}", "data.datasets=[{out}/data/{suite}]",
          "data.tokenizers={out}/tokenizers", "data.cache_dir={out}/cache", "train.steps={steps_budget_16k}",
          "train.eval_every=250", "train.save_every=250", "model.history=1", "data.wm_ratio=0.2",
          "model.backbone.hidden_size=128", "model.backbone.intermediate_size=344", "data.group_by_kind=true"]
    outputs: ["{out}/small_clean_budget_16k/checkpoints/last"]
  - name: "eval_small_clean_budget_16k_{mode}"
    foreach: [{mode: [continuous, discrete]}]
    run: [rynn-eval, --policy, "{out}/small_clean_budget_16k/checkpoints/last", --mode, "{mode}", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_clean_budget_16k_{mode}"]
    outputs: ["{out}/eval/small_clean_budget_16k_{mode}/results.json"]
  # Section 27, the long suite's recoveries alone: small_dart_xyz_budget_16k's run on the DART-xyz demos alone (the
  # clean share dropped instead of the DART share, so 16,000 steps see each DART frame about 1.5x as often), its two
  # heads on the same held-out episodes. Last, for the same reason as above:
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only train_small_dartonly_budget_16k out=runs/ladder_long \
  #       vars.suite=long
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dartonly_budget_16k_continuous,\
  #       eval_small_dartonly_budget_16k_discrete out=runs/ladder_long vars.suite=long
  - name: train_small_dartonly_budget_16k
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}",
          "name=small_dartonly_budget_16k", "out_dir={out}", "data.datasets=[{out}/data/{suite}_dart_xyz]",
          "data.tokenizers={out}/tokenizers", "data.cache_dir={out}/cache", "train.steps={steps_budget_16k}",
          "train.eval_every=250", "train.save_every=250", "model.history=1", "data.wm_ratio=0.2",
          "model.backbone.hidden_size=128", "model.backbone.intermediate_size=344", "data.group_by_kind=true"]
    outputs: ["{out}/small_dartonly_budget_16k/checkpoints/last"]
  - name: "eval_small_dartonly_budget_16k_{mode}"
    foreach: [{mode: [continuous, discrete]}]
    run: [rynn-eval, --policy, "{out}/small_dartonly_budget_16k/checkpoints/last", --mode, "{mode}", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dartonly_budget_16k_{mode}"]
    outputs: ["{out}/eval/small_dartonly_budget_16k_{mode}/results.json"]
  # Section 25's cheaper pick, so that the picked policy fits the 2 hours: the same selection on init states
  # 0..{select_episodes_short}-1 only (half the episodes, under {out}/select5), its pick, and the pick on the
  # held-out init states. Last, for the same reason as above:
  #   rynn-pipeline recipes/ladder.yaml --only select5_small_dart_xyz_budget_16k_refit_continuous,\
  #       select5_small_dart_xyz_budget_16k_refit_discrete,pick_heads5_small_dart_xyz_budget_16k_refit,\
  #       eval_small_dart_xyz_budget_16k_refit_picked5 out=runs/ladder_goal vars.suite=goal
  - name: "select5_small_dart_xyz_budget_16k_refit_{mode}"
    foreach: [{mode: [continuous, discrete]}]
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_refit", --mode, "{mode}", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{select_episodes_short}", --first-init-state, "{first_select}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/select5/small_dart_xyz_budget_16k_refit_{mode}"]
    outputs: ["{out}/select5/small_dart_xyz_budget_16k_refit_{mode}/results.json"]
  - name: pick_heads5_small_dart_xyz_budget_16k_refit
    run: [rynn-pick-heads, "{out}/select5/small_dart_xyz_budget_16k_refit_continuous",
          "{out}/select5/small_dart_xyz_budget_16k_refit_discrete", --out,
          "{out}/select5/small_dart_xyz_budget_16k_refit_picked.json"]
    outputs: ["{out}/select5/small_dart_xyz_budget_16k_refit_picked.json"]
  - name: eval_small_dart_xyz_budget_16k_refit_picked5
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_refit", --mode, continuous, --policy-option,
          "task_modes={out}/select5/small_dart_xyz_budget_16k_refit_picked.json", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_budget_16k_refit_picked5"]
    outputs: ["{out}/eval/small_dart_xyz_budget_16k_refit_picked5/results.json"]
  # Section 28, a faster step: small_dart_xyz_budget_16k's run under bf16 autocast (this CPU has AVX512-BF16;
  # 1.33x the steps a second, measured side by side), so the same 2 hours hold {steps_bf16} steps; its refit, also
  # under bf16 autocast (--bf16), both heads' cheaper selection, the pick, and the held-out evaluations. Last, for
  # the same reason as above:
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_bf16,refit_small_dart_xyz_bf16 \
  #       out=runs/ladder_goal vars.suite=goal
  #   rynn-pipeline recipes/ladder.yaml --only select5_small_dart_xyz_bf16_refit_continuous,\
  #       select5_small_dart_xyz_bf16_refit_discrete,pick_heads5_small_dart_xyz_bf16_refit,\
  #       eval_small_dart_xyz_bf16_refit_picked5,eval_small_dart_xyz_bf16_refit_continuous,\
  #       eval_small_dart_xyz_bf16_discrete out=runs/ladder_goal vars.suite=goal
  - name: train_small_dart_xyz_bf16
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}",
          "name=small_dart_xyz_bf16", "out_dir={out}", "data.datasets=[{out}/data/{suite},{out}/data/{suite}_dart_xyz]",
          "data.tokenizers={out}/tokenizers", "data.cache_dir={out}/cache", "train.steps={steps_bf16}",
          "train.eval_every=250", "train.save_every=250", "model.history=1", "data.wm_ratio=0.2",
          "model.backbone.hidden_size=128", "model.backbone.intermediate_size=344", "data.group_by_kind=true",
          "train.mixed_precision=bf16"]
    outputs: ["{out}/small_dart_xyz_bf16/checkpoints/last"]
  - name: refit_small_dart_xyz_bf16
    run: [rynn-refit-head, "{out}/small_dart_xyz_bf16/checkpoints/last", --out, "{out}/small_dart_xyz_bf16_refit",
          --steps, "{refit_steps}", --bf16]
    outputs: ["{out}/small_dart_xyz_bf16_refit/head_refit.json"]
  - name: "select5_small_dart_xyz_bf16_refit_{mode}"
    foreach: [{mode: [continuous, discrete]}]
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_bf16_refit", --mode, "{mode}", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{select_episodes_short}", --first-init-state, "{first_select}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/select5/small_dart_xyz_bf16_refit_{mode}"]
    outputs: ["{out}/select5/small_dart_xyz_bf16_refit_{mode}/results.json"]
  - name: pick_heads5_small_dart_xyz_bf16_refit
    run: [rynn-pick-heads, "{out}/select5/small_dart_xyz_bf16_refit_continuous",
          "{out}/select5/small_dart_xyz_bf16_refit_discrete", --out,
          "{out}/select5/small_dart_xyz_bf16_refit_picked.json"]
    outputs: ["{out}/select5/small_dart_xyz_bf16_refit_picked.json"]
  - name: eval_small_dart_xyz_bf16_refit_picked5
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_bf16_refit", --mode, continuous, --policy-option,
          "task_modes={out}/select5/small_dart_xyz_bf16_refit_picked.json", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_bf16_refit_picked5"]
    outputs: ["{out}/eval/small_dart_xyz_bf16_refit_picked5/results.json"]
  - name: "eval_small_dart_xyz_bf16_{head}"
    foreach: [{head: [refit_continuous], policy: [small_dart_xyz_bf16_refit], mode: [continuous]},
              {head: [discrete], policy: [small_dart_xyz_bf16/checkpoints/last], mode: [discrete]}]
    run: [rynn-eval, --policy, "{out}/{policy}", --mode, "{mode}", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_bf16_{head}"]
    outputs: ["{out}/eval/small_dart_xyz_bf16_{head}/results.json"]
  # Section 29, the continuous head's yaw: the L1 head's yaw (dim 5) is a constant on every backbone (its spread
  # over demo frames 0.0001-0.0006 against the demos' 0.11-0.23), since 92-97% of the yaw labels are 0 and an L1
  # fit sits at their median; the discrete head follows it (correlation 1.00). The refit of section 23's backbone
  # with yaw classified into the head's bins instead (--binned-dims 5), its held-out evaluation, and section 25's
  # cheaper pick against the same backbone's discrete head (whose selection runs there already). Last, for the
  # same reason as above; goal and long the same way:
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only refit_small_dart_xyz_budget_16k_binyaw \
  #       out=runs/ladder_goal vars.suite=goal
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_binyaw_continuous,\
  #       select5_small_dart_xyz_budget_16k_binyaw_continuous,pick_heads5_small_dart_xyz_budget_16k_binyaw,\
  #       eval_small_dart_xyz_budget_16k_binyaw_picked5 out=runs/ladder_goal vars.suite=goal
  - name: refit_small_dart_xyz_budget_16k_binyaw
    run: [rynn-refit-head, "{out}/small_dart_xyz_budget_16k/checkpoints/last", --out,
          "{out}/small_dart_xyz_budget_16k_binyaw", --steps, "{refit_steps}", --binned-dims, "5"]
    outputs: ["{out}/small_dart_xyz_budget_16k_binyaw/head_refit.json"]
  - name: eval_small_dart_xyz_budget_16k_binyaw_continuous
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_binyaw", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_budget_16k_binyaw_continuous"]
    outputs: ["{out}/eval/small_dart_xyz_budget_16k_binyaw_continuous/results.json"]
  - name: select5_small_dart_xyz_budget_16k_binyaw_continuous
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_binyaw", --mode, continuous, --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{select_episodes_short}", --first-init-state, "{first_select}",
          --seed, "{eval_seed}", --workers, "{workers}", --out,
          "{out}/select5/small_dart_xyz_budget_16k_binyaw_continuous"]
    outputs: ["{out}/select5/small_dart_xyz_budget_16k_binyaw_continuous/results.json"]
  - name: pick_heads5_small_dart_xyz_budget_16k_binyaw
    run: [rynn-pick-heads, "{out}/select5/small_dart_xyz_budget_16k_binyaw_continuous",
          "{out}/select5/small_dart_xyz_budget_16k_refit_discrete", --out,
          "{out}/select5/small_dart_xyz_budget_16k_binyaw_picked.json"]
    outputs: ["{out}/select5/small_dart_xyz_budget_16k_binyaw_picked.json"]
  - name: eval_small_dart_xyz_budget_16k_binyaw_picked5
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_binyaw", --mode, continuous, --policy-option,
          "task_modes={out}/select5/small_dart_xyz_budget_16k_binyaw_picked.json", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_budget_16k_binyaw_picked5"]
    outputs: ["{out}/eval/small_dart_xyz_budget_16k_binyaw_picked5/results.json"]
  # Section 29 (cont.), yaw binned in training: the refit cannot give the head what its frozen features lack, so
  # section 28's bf16 run at {steps_budget_16k} steps with the head's yaw classified into bins from the first step
  # (model.head.binned_dims=[5]): the bins' cross-entropy then reaches the backbone, as the discrete head's does.
  # Its joint heads on the held-out episodes, and section 25's cheaper pick between them. Last, as above:
  #   OMP_NUM_THREADS=2 rynn-pipeline recipes/ladder.yaml --only train_small_dart_xyz_bf16_binyaw \
  #       out=runs/ladder_goal vars.suite=goal
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_bf16_binyaw_continuous,\
  #       eval_small_dart_xyz_bf16_binyaw_discrete,select5_small_dart_xyz_bf16_binyaw_continuous,\
  #       select5_small_dart_xyz_bf16_binyaw_discrete,pick_heads5_small_dart_xyz_bf16_binyaw,\
  #       eval_small_dart_xyz_bf16_binyaw_picked5 out=runs/ladder_goal vars.suite=goal
  - name: train_small_dart_xyz_bf16_binyaw
    run: [accelerate, launch, --config_file, "{accelerate_config}", -m, rynn.train, "{recipe}",
          "name=small_dart_xyz_bf16_binyaw", "out_dir={out}",
          "data.datasets=[{out}/data/{suite},{out}/data/{suite}_dart_xyz]", "data.tokenizers={out}/tokenizers",
          "data.cache_dir={out}/cache", "train.steps={steps_budget_16k}", "train.eval_every=250",
          "train.save_every=250", "model.history=1", "data.wm_ratio=0.2", "model.backbone.hidden_size=128",
          "model.backbone.intermediate_size=344", "data.group_by_kind=true", "train.mixed_precision=bf16",
          "model.head.binned_dims=[5]"]
    outputs: ["{out}/small_dart_xyz_bf16_binyaw/checkpoints/last"]
  - name: "eval_small_dart_xyz_bf16_binyaw_{mode}"
    foreach: [{mode: [continuous, discrete]}]
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_bf16_binyaw/checkpoints/last", --mode, "{mode}",
          --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state,
          "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}", --out,
          "{out}/eval/small_dart_xyz_bf16_binyaw_{mode}"]
    outputs: ["{out}/eval/small_dart_xyz_bf16_binyaw_{mode}/results.json"]
  - name: "select5_small_dart_xyz_bf16_binyaw_{mode}"
    foreach: [{mode: [continuous, discrete]}]
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_bf16_binyaw/checkpoints/last", --mode, "{mode}",
          --suite, "{suite}", --tasks, "{tasks}", --episodes, "{select_episodes_short}", --first-init-state,
          "{first_select}", --seed, "{eval_seed}", --workers, "{workers}", --out,
          "{out}/select5/small_dart_xyz_bf16_binyaw_{mode}"]
    outputs: ["{out}/select5/small_dart_xyz_bf16_binyaw_{mode}/results.json"]
  - name: pick_heads5_small_dart_xyz_bf16_binyaw
    run: [rynn-pick-heads, "{out}/select5/small_dart_xyz_bf16_binyaw_continuous",
          "{out}/select5/small_dart_xyz_bf16_binyaw_discrete", --out,
          "{out}/select5/small_dart_xyz_bf16_binyaw_picked.json"]
    outputs: ["{out}/select5/small_dart_xyz_bf16_binyaw_picked.json"]
  - name: eval_small_dart_xyz_bf16_binyaw_picked5
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_bf16_binyaw/checkpoints/last", --mode, continuous,
          --policy-option, "task_modes={out}/select5/small_dart_xyz_bf16_binyaw_picked.json", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_bf16_binyaw_picked5"]
    outputs: ["{out}/eval/small_dart_xyz_bf16_binyaw_picked5/results.json"]
  # Section 29 (cont.), the zero bin: a bin decodes to its centre, half a bin off the experts' exact 0 (goal's yaw:
  # +0.0049, so 0.0024 rad of wrist turn a step). The discrete heads of section 23's run and of the binned-yaw run,
  # and that run's binned-yaw continuous head, with the zero bins decoded as exactly 0 (exact_zero). Last, as above:
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_discrete_exact0,\
  #       eval_small_dart_xyz_bf16_binyaw_continuous_exact0,eval_small_dart_xyz_bf16_binyaw_discrete_exact0 \
  #       out=runs/ladder_goal vars.suite=goal
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_discrete_exact0 out=runs/ladder_long \
  #       vars.suite=long
  - name: "eval_{run}_{mode}_exact0"
    foreach: [{run: [small_dart_xyz_budget_16k], mode: [discrete]},
              {run: [small_dart_xyz_bf16_binyaw], mode: [continuous, discrete]}]
    run: [rynn-eval, --policy, "{out}/{run}/checkpoints/last", --mode, "{mode}", --policy-option, "exact_zero=true",
          --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state,
          "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/{run}_{mode}_exact0"]
    outputs: ["{out}/eval/{run}_{mode}_exact0/results.json"]
  # Section 30, how a chunk is executed: section 23's heads re-planning after every step (n_action_steps=1), and
  # with ACT's temporal ensembling (a chunk every step, each step's action the weighted mean of every chunk's
  # prediction for it, ACT's coefficient 0.01; docs/INFERENCE.md), against the whole K = 5 chunk open loop
  # (eval_small_dart_xyz_budget_16k_{continuous,discrete}); and the discrete head sampling its bins at
  # temperature 1 instead of taking the likeliest (every failure is the step limit: a greedy policy that hovers
  # hovers the same way every step). Last, as above:
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_continuous_te,\
  #       eval_small_dart_xyz_budget_16k_discrete_te,eval_small_dart_xyz_budget_16k_continuous_replan1,\
  #       eval_small_dart_xyz_budget_16k_discrete_replan1,eval_small_dart_xyz_budget_16k_discrete_sample \
  #       out=runs/ladder_goal vars.suite=goal
  - name: "eval_small_dart_xyz_budget_16k_{mode}_{lever}"
    foreach: [{mode: [continuous, discrete], lever: [te], option: ["temporal_ensemble=0.01"]},
              {mode: [continuous, discrete], lever: [replan1], option: ["n_action_steps=1"]},
              {mode: [discrete], lever: [sample], option: ["temperature=1.0"]}]
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k/checkpoints/last", --mode, "{mode}",
          --policy-option, "{option}", --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}",
          --out, "{out}/eval/small_dart_xyz_budget_16k_{mode}_{lever}"]
    outputs: ["{out}/eval/small_dart_xyz_budget_16k_{mode}_{lever}/results.json"]
  # Section 31, temporal ensembling on section 23's refit head (52 open loop) and on the selection states of
  # section 25's cheaper pick (init states 0-4); section 25's pick with the ensembled refit head as a third
  # candidate (its tasks get {mode, temporal_ensemble} in the task_modes file), and its held-out evaluation. Last,
  # as above (section 25's select5 stages first):
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_refit_continuous_te,\
  #       select5_small_dart_xyz_budget_16k_refit_continuous_te,pick_heads5_small_dart_xyz_budget_16k_refit_te,\
  #       eval_small_dart_xyz_budget_16k_refit_picked5_te out=runs/ladder_goal vars.suite=goal
  - name: "{stage}_small_dart_xyz_budget_16k_refit_continuous_te"
    foreach: [{stage: [eval], episodes: ["{heldout_episodes}"], first: ["{first_heldout}"], folder: [eval]},
              {stage: [select5], episodes: ["{select_episodes_short}"], first: ["{first_select}"], folder: [select5]}]
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_refit", --mode, continuous, --policy-option,
          "temporal_ensemble=0.01", --suite, "{suite}", --tasks, "{tasks}", --episodes, "{episodes}",
          --first-init-state, "{first}", --seed, "{eval_seed}", --workers, "{workers}",
          --out, "{out}/{folder}/small_dart_xyz_budget_16k_refit_continuous_te"]
    outputs: ["{out}/{folder}/small_dart_xyz_budget_16k_refit_continuous_te/results.json"]
  - name: pick_heads5_small_dart_xyz_budget_16k_refit_te
    run: [rynn-pick-heads, "{out}/select5/small_dart_xyz_budget_16k_refit_continuous",
          "{out}/select5/small_dart_xyz_budget_16k_refit_discrete",
          "{out}/select5/small_dart_xyz_budget_16k_refit_continuous_te", --out,
          "{out}/select5/small_dart_xyz_budget_16k_refit_picked_te.json"]
    outputs: ["{out}/select5/small_dart_xyz_budget_16k_refit_picked_te.json"]
  - name: eval_small_dart_xyz_budget_16k_refit_picked5_te
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_refit", --mode, continuous, --policy-option,
          "task_modes={out}/select5/small_dart_xyz_budget_16k_refit_picked_te.json", --suite, "{suite}",
          --tasks, "{tasks}", --episodes, "{heldout_episodes}", --first-init-state, "{first_heldout}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/small_dart_xyz_budget_16k_refit_picked5_te"]
    outputs: ["{out}/eval/small_dart_xyz_budget_16k_refit_picked5_te/results.json"]
  # Section 31, the chunk's open-loop commitment: the refit head executing 3 of each chunk's 5 actions (and 2) before
  # re-planning. The traced bowl failures stop 4-6 cm past the bowl's centre at the end of a full-speed chunk;
  # re-planning every step costs both heads. Last, as above:
  #   rynn-pipeline recipes/ladder.yaml --only eval_small_dart_xyz_budget_16k_refit_continuous_replan3,\
  #       eval_small_dart_xyz_budget_16k_refit_continuous_replan2 out=runs/ladder_goal vars.suite=goal
  - name: "eval_small_dart_xyz_budget_16k_refit_continuous_replan{n}"
    foreach: [{n: [3, 2]}]
    run: [rynn-eval, --policy, "{out}/small_dart_xyz_budget_16k_refit", --mode, continuous, --policy-option,
          "n_action_steps={n}", --suite, "{suite}", --tasks, "{tasks}", --episodes, "{heldout_episodes}",
          --first-init-state, "{first_heldout}", --seed, "{eval_seed}", --workers, "{workers}",
          --out, "{out}/eval/small_dart_xyz_budget_16k_refit_continuous_replan{n}"]
    outputs: ["{out}/eval/small_dart_xyz_budget_16k_refit_continuous_replan{n}/results.json"]
  - name: results
    builtin: results
    args:
      out: "{out}"
    outputs: ["{out}/results.md"]
