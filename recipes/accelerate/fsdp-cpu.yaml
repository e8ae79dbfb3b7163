# FSDP2 on CPU (gloo): the sharded-checkpoint path of recipes/accelerate/fsdp.yaml, checked without a GPU
# (tests/training/test_fsdp_cpu.py). Usage:
#   OMP_NUM_THREADS=1 accelerate launch --config_file recipes/accelerate/fsdp-cpu.yaml --num_processes 2 \
#     --main_process_port 29511 -m rynn.train recipes/tiny-cpu.yaml train.steps=4 train.save_every=2
# accelerate itself runs FSDP only on GPUs: on a machine without one, every process of this launch would train
# alone (a one-process run each, all writing one run folder, a full one-process state). rynn.training.loop's
# make_accelerator sees the FSDP launch without a GPU and gives it a gloo process group and this FSDP plugin.
# `use_cpu` below does not reach the processes of an FSDP launch (accelerate's torchrun launcher drops it); do not
# pass `--cpu` either: that starts one plain process whatever --num_processes says. On a GPU machine this file is
# ordinary FSDP in float32.
compute_environment: LOCAL_MACHINE
distributed_type: FSDP
use_cpu: true
mixed_precision: 'no'
num_processes: 2
num_machines: 1
machine_rank: 0
rdzv_backend: static
same_network: true
downcast_bf16: 'no'
debug: false
fsdp_config:
  fsdp_version: 2
  fsdp_auto_wrap_policy: TRANSFORMER_BASED_WRAP   # the decoder blocks RynnModel lists in _no_split_modules
  fsdp_reshard_after_forward: true
  fsdp_state_dict_type: SHARDED_STATE_DICT        # training_state/ holds one .distcp file per process
  fsdp_offload_params: false
  fsdp_cpu_ram_efficient_loading: false
  fsdp_activation_checkpointing: false
