# Paper-scale tokenizers (RynnVLA-002): 256 px frames, factor 16 -> 16x16 codes, codebook 8192. GPU only.
name: paper
views: [agentview, wrist]
vq:
  image_size: 256
  factor: 16
  codebook_size: 8192
  code_dim: 256
  channels: [64, 128, 128, 256, 256]
  num_res_blocks: 2
vq_train:
  steps: 40000
  batch_size: 64
  lr: 0.0005
  warmup_steps: 1000
  recon_loss: l1+l2
  use_discriminator: true
  disc_weight: 0.1
  disc_start: 10000
  max_frames: 200000
  val_fraction: 0.05
  seed: 0
text:
  vocab_size: 2048
  max_tokens: 64
state_action:
  n_bins: 256
  # robust range with room outside the demos: a missed grasp (fingers at 0) and tilt corrections get bins
  stats: quantile
  quantiles: [0.01, 0.99]
  margin: 0.25
  min_span: 0.2
  action_keep_dims: [6]
