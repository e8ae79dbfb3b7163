# Tiny tokenizers for tests and CPU demos: 64 px frames, factor 8 -> 8x8 codes per view.
# Trains in a few minutes on 2 CPU cores (rynn-tokenizer build --config tokenizers/tiny.yaml ...).
name: tiny
views: [agentview, wrist]
vq:
  image_size: 64
  factor: 8
  codebook_size: 512
  code_dim: 32
  channels: [16, 32, 32, 64]
  num_res_blocks: 1
vq_train:
  steps: 300
  batch_size: 32
  lr: 0.002
  warmup_steps: 30
  recon_loss: l1+l2
  max_frames: 8000
  val_fraction: 0.1
  seed: 0
text:
  vocab_size: 512
  max_tokens: 48
state_action:
  n_bins: 256
  # robust range with room outside the demos: a missed grasp (fingers at 0) and tilt corrections get bins
  stats: quantile
  quantiles: [0.01, 0.99]
  margin: 0.25
  min_span: 0.2
  action_keep_dims: [6]
