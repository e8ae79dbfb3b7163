# Base recipe: a ~220M-parameter Llama-style model on one GPU in bf16 (the whole suite, K = 10).
#   accelerate launch --config_file recipes/accelerate/multi_gpu.yaml --num_processes 1 \
#     -m rynn.train recipes/base-gpu.yaml
# (more GPUs: raise --num_processes; batch_size is per GPU).
name: base-gpu
out_dir: runs
model:
  chunk_size: 10
  history: 2
  views: [agentview, wrist]
  backbone:
    kind: llama
    hidden_size: 1024
    num_layers: 16
    num_heads: 16
    intermediate_size: 2816
    max_position_embeddings: 2048
    attn_implementation: sdpa
  head:
    hidden_size: 256
    num_layers: 2
    num_heads: 4
  loss: {w_action: 1.0, w_img: 1.0, alpha: 10.0, z_loss: 1.0e-4}
data:
  datasets: [data/spatial, data/object, data/goal, data/long]
  tokenizers: runs/tokenizers/all
  cache_dir: data/cache
  wm_ratio: 0.5
  held_out_fraction: 0.05
  num_workers: 4
train:
  steps: 30000
  batch_size: 32
  grad_accum: 1
  lr: 3.0e-4
  min_lr_ratio: 0.1
  warmup_steps: 1000
  weight_decay: 0.05
  grad_clip: 1.0
  mixed_precision: bf16
  seed: 0
  log_every: 20
  eval_every: 1000
  eval_batches: 16
  save_every: 2000
  keep_last: 3
