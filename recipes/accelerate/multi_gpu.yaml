# Data-parallel (DDP) over the GPUs of one machine. Pass the process count on the command line:
#   accelerate launch --config_file recipes/accelerate/multi_gpu.yaml --num_processes N -m rynn.train RECIPE
# For several machines add --num_machines, --machine_rank, --main_process_ip and --main_process_port.
compute_environment: LOCAL_MACHINE
distributed_type: MULTI_GPU
mixed_precision: bf16
gpu_ids: all
num_machines: 1
machine_rank: 0
rdzv_backend: static
same_network: true
downcast_bf16: 'no'
debug: false
