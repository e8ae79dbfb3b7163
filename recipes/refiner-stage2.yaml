# GeoRefiner stage 2, the full refiner (rynn.refine.train), from stage 1: synthetic perturbations of the expert's
# chunks (rynn.refine.errors, the same family as the noisy-expert base), loss Eq. 6.
#   accelerate launch --config_file recipes/accelerate/cpu.yaml -m rynn.refine.train recipes/refiner-stage2.yaml
name: refiner-stage2
stage: 2
out: runs/refiner/stage2
init_from: runs/refiner/stage1/refiner
model: {lambda_gate: 0.01, lambda_smooth: 0.1}
data: {suite: spatial, episodes: 2, image_size: 64}
train: {steps: 600, batch_size: 16, lr: 1.0e-3}
