# GeoRefiner stage 1, geometry pretraining (rynn.refine.train): depth + region heads on expert episodes of the
# spatial suite rendered with depth and segmentation at 64 px. A few minutes on a CPU.
#   accelerate launch --config_file recipes/accelerate/cpu.yaml -m rynn.refine.train recipes/refiner-stage1.yaml
name: refiner-stage1
stage: 1
out: runs/refiner/stage1
model: {chunk_size: 8, chunk_anchor: end, hidden: 64, heads: 4, image_size: 64, patch: 8, region_queries: 4}
data: {suite: spatial, episodes: 2, image_size: 64}
train: {steps: 300, batch_size: 16, lr: 1.0e-3}
