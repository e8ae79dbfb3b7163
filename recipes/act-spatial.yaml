# A LeRobot baseline on a rynn dataset: ACT trained with lerobot-train (LeRobot 0.6.1) on a rynn-recorded
# LeRobotDataset, then evaluated by rynn-eval on held-out init states (the loader is
# rynn/integrations/lerobot/policy_loader.py; rynn-eval renders at the image size ACT was trained on).
#   rynn-pipeline recipes/act-spatial.yaml                                  (dataset: the ladder's recording)
#   rynn-pipeline recipes/act-spatial.yaml vars.dataset=runs/demo/data/spatial vars.act_steps=500
#   OMP_NUM_THREADS=1 rynn-pipeline recipes/act-spatial.yaml               (beside other jobs on a small CPU)
# The dataset must exist (e.g. the `record` stage of recipes/ladder.yaml: 64 px, 40 demos per task, init states
# 0..39); evaluation uses init states 40..49, which it was not recorded from.
# Offline: nothing is downloaded. The ResNet-18 backbone starts from random weights
# (--policy.pretrained_backbone_weights=null is draccus's spelling of None), so images are normalized with the
# dataset's own statistics rather than ImageNet's, and the learning rate is raised from ACT's 1e-5 (tuned for a
# pretrained backbone). The policy sizes are the CPU-sized ones below (16M parameters, 11M of them the ResNet).
# Cost measured on this 2-core machine, 1 torch thread, beside another training job: 64 px images, batch 8,
# about 1.55 s/step, plus about 25 s of start-up; budget act_steps accordingly (4000 steps took 99.9 min beside
# the rynn run of docs/RESULTS.md, section 10).
# An interrupted training resumes from its last checkpoint (every save_freq steps); one interrupted before its
# first checkpoint has nothing to resume from: delete {out}/act and {out}/.stages/train_act.json and rerun.
title: "ACT (LeRobot) on the {suite} suite"
out: runs/act-spatial
vars:
  dataset: runs/ladder/data/spatial   # a rynn-record output folder (LeRobotDataset v3)
  suite: spatial
  tasks: "0,1,2,3,4,5,6,7,8,9"
  act_steps: 4000                      # docs/RESULTS.md, section 10: 99.9 min beside rynn's 100.5-min small_long run
  batch_size: 8
  save_freq: 500
  log_freq: 50
  seed: 1000
  lr: 1e-4                             # policy and backbone learning rate
  dim_model: 256
  n_heads: 8
  dim_feedforward: 1024
  n_encoder_layers: 2
  n_decoder_layers: 1
  n_vae_encoder_layers: 2
  chunk_size: 10                       # 0.5 s of actions at the suite's 20 fps
  n_action_steps: 10                   # <= chunk_size (ACTConfig checks)
  first_heldout: 40
  heldout_episodes: 10
  eval_seed: 7
  workers: 2
stages:
  - name: train_act
    run: [lerobot-train, "--dataset.repo_id=rynn/{suite}", "--dataset.root={dataset}",
          --dataset.use_imagenet_stats=false,
          --policy.type=act, --policy.pretrained_backbone_weights=null, --policy.device=cpu,
          --policy.push_to_hub=false, --policy.use_amp=false,
          "--policy.dim_model={dim_model}", "--policy.n_heads={n_heads}",
          "--policy.dim_feedforward={dim_feedforward}", "--policy.n_encoder_layers={n_encoder_layers}",
          "--policy.n_decoder_layers={n_decoder_layers}", "--policy.n_vae_encoder_layers={n_vae_encoder_layers}",
          "--policy.chunk_size={chunk_size}", "--policy.n_action_steps={n_action_steps}",
          "--policy.optimizer_lr={lr}", "--policy.optimizer_lr_backbone={lr}",
          "--steps={act_steps}", "--batch_size={batch_size}", --num_workers=0,
          "--save_freq={save_freq}", "--log_freq={log_freq}", "--seed={seed}", "--job_name=act_{suite}",
          "--output_dir={out}/act", --wandb.enable=false]
    resume: [--resume=true, "--config_path={out}/act/checkpoints/last/pretrained_model/train_config.json"]
    # lerobot-train refuses an existing output folder, so a changed stage starts by deleting {out}/act
    outputs: ["{out}/act", "{out}/act/checkpoints/last/pretrained_model"]
  - name: eval_act
    run: [rynn-eval, --policy, "{out}/act/checkpoints/last/pretrained_model", --suite, "{suite}",
          --tasks, "{tasks}", --first-init-state, "{first_heldout}", --episodes, "{heldout_episodes}",
          --seed, "{eval_seed}", --workers, "{workers}", --out, "{out}/eval/act"]
    outputs: ["{out}/eval/act/results.json"]
