# Tiny recipe: a ~4M-parameter Llama-style model on the spatial suite, about 15 minutes on 2 CPU cores.
#   accelerate launch --config_file recipes/accelerate/cpu.yaml -m rynn.train recipes/tiny-cpu.yaml
#   rynn-train recipes/tiny-cpu.yaml train.steps=200          (any key can be overridden like this)
# Needs the recorded dataset (rynn-record --suite spatial --out data/spatial) and a tokenizer set
# (rynn-tokenizer ... --out runs/tokenizers/spatial); VQ codes are cached under data/cache on first use.
name: tiny-cpu
out_dir: runs
model:
  chunk_size: 5          # K
  history: 1             # M image frames per view (the h1_wm rung of docs/RESULTS.md, section 4)
  views: [agentview, wrist]
  backbone:
    kind: llama
    hidden_size: 256
    num_layers: 4
    num_heads: 4
    intermediate_size: 688
    max_position_embeddings: 1024
    attn_implementation: sdpa
  head:
    hidden_size: 128
    num_layers: 2
    num_heads: 4
  image_embed:           # image tokens also embed their VQ codebook vector and 2-D grid place (docs/RESULTS.md:
    codebook: true       # the v1_img rung, held-out action L1 0.055 against 0.070 without, discrete head 6/50
    pos2d: true          # against 0/50)
  loss:
    w_action: 1.0
    w_img: 1.0
    alpha: 10.0
    z_loss: 0.0
data:
  datasets: [data/spatial]
  tokenizers: runs/tokenizers/spatial
  cache_dir: data/cache
  wm_ratio: 0.2          # world-model share of the items: at 0.5 the policy learned no lateral motion in 1100
                         # steps; at 0.2 it follows it (x correlation 0.87 against 0.38; docs/RESULTS.md, section 4)
  held_out_fraction: 0.1
  num_workers: 0
train:
  steps: 450
  batch_size: 16
  grad_accum: 1
  lr: 1.0e-3
  min_lr_ratio: 0.1
  warmup_steps: 30
  weight_decay: 0.05
  grad_clip: 1.0
  mixed_precision: 'no'
  seed: 0
  log_every: 10
  eval_every: 50
  eval_batches: 4
  save_every: 100
  keep_last: 3
