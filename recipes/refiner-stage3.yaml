# GeoRefiner stage 3, adapter only (rynn.refine.train), from stage 2: the benchmark adapter's MLPs tune on the
# object suite (held out from stages 1-2): 10 tasks x 10 init states = 100 trajectories; the rest is frozen.
#   accelerate launch --config_file recipes/accelerate/cpu.yaml -m rynn.refine.train recipes/refiner-stage3.yaml
name: refiner-stage3
stage: 3
out: runs/refiner/stage3
init_from: runs/refiner/stage2/refiner
data: {suite: object, episodes: 10, image_size: 64}
train: {steps: 200, batch_size: 16, lr: 1.0e-3}
