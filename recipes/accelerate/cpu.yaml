# One CPU process (the tiny recipe). Usage:
#   accelerate launch --config_file recipes/accelerate/cpu.yaml -m rynn.train recipes/tiny-cpu.yaml
compute_environment: LOCAL_MACHINE
distributed_type: 'NO'
use_cpu: true
mixed_precision: 'no'
num_machines: 1
machine_rank: 0
debug: false
