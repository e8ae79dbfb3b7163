# Paper layout (RynnVLA-002): a 7B Chameleon backbone loaded from a local Hugging Face checkpoint, resized to
# the shared vocabulary, trained with FSDP in bf16, K = 10, M = 2, both views and the state. Give the path:
#   accelerate launch --config_file recipes/accelerate/fsdp.yaml --num_processes 8 -m rynn.train \
#     recipes/chameleon-7b.yaml model.backbone.pretrained_path=/path/to/chameleon-7b
# Note: the rows of the checkpoint's embedding table are kept where they are; they carry meaning for rynn's
# text ids only if the text tokenizer is the checkpoint's own BPE (data: a tokenizer set built with it).
name: chameleon-7b
out_dir: runs
model:
  chunk_size: 10
  history: 2
  views: [agentview, wrist]
  backbone:
    kind: pretrained
    pretrained_path: null   # required: a local folder with config.json + weights
    attn_implementation: sdpa
    gradient_checkpointing: true
  head:
    hidden_size: 1024       # 0.25 x the backbone width, as in RynnVLA-002's action transformer
    num_layers: 2
    num_heads: 4
    dropout: 0.1
  loss: {w_action: 1.0, w_img: 1.0, alpha: 10.0, z_loss: 1.0e-5}
data:
  datasets: [data/spatial, data/object, data/goal, data/long]
  tokenizers: runs/tokenizers/chameleon
  cache_dir: data/cache
  wm_ratio: 0.5
  held_out_fraction: 0.02
  num_workers: 4
train:
  steps: 40000
  batch_size: 4
  grad_accum: 4
  lr: 2.0e-5
  min_lr_ratio: 0.1
  warmup_steps: 500
  weight_decay: 0.1
  grad_clip: 4.0
  mixed_precision: bf16
  seed: 0
  log_every: 10
  eval_every: 1000
  eval_batches: 8
  save_every: 1000
  keep_last: 2
