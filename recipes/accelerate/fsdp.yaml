# Fully sharded data parallel (FSDP2) for backbones that do not fit one GPU (recipes/chameleon-7b.yaml):
#   accelerate launch --config_file recipes/accelerate/fsdp.yaml --num_processes N -m rynn.train RECIPE
# Decoder blocks are wrapped automatically (the model lists them in _no_split_modules). Checkpoints gather a
# full model.safetensors on the main process; the resumable training state is saved sharded.
# (training_state/pytorch_model_fsdp_0/ and optimizer_0/: one __<rank>_0.distcp file per process.)
# recipes/accelerate/fsdp-cpu.yaml runs the same path on CPU (gloo), without a GPU (docs/TRAINING.md).
compute_environment: LOCAL_MACHINE
distributed_type: FSDP
mixed_precision: bf16
gpu_ids: all
num_machines: 1
machine_rank: 0
rdzv_backend: static
same_network: true
downcast_bf16: 'no'
debug: false
fsdp_config:
  fsdp_version: 2
  fsdp_auto_wrap_policy: TRANSFORMER_BASED_WRAP
  fsdp_reshard_after_forward: true
  fsdp_state_dict_type: SHARDED_STATE_DICT
  fsdp_offload_params: false
  fsdp_cpu_ram_efficient_loading: false
  fsdp_activation_checkpointing: false
