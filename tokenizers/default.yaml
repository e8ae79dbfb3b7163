# Default tokenizers: 128 px frames (the suite's default), factor 16 -> 8x8 codes per view.
name: default
views: [agentview, wrist]
vq:
  image_size: 128
  factor: 16
  codebook_size: 1024
  code_dim: 64
  channels: [32, 64, 64, 128, 128]
  num_res_blocks: 1
vq_train:
  steps: 4000
  batch_size: 32
  lr: 0.001
  warmup_steps: 100
  recon_loss: l1+l2
  max_frames: 40000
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
