# On every rendered RGB observation (both views; depth and segmentation stay exact): a Gaussian blur of sigma
# uniform(lo, hi) pixels, then additive Gaussian pixel noise of standard deviation uniform(lo, hi) in 0-255 units,
# rounded and clipped to uint8. Both sigmas are drawn once per episode; the noise is fresh every frame, from the
# episode's own random stream.
description: Gaussian pixel noise and blur on the rendered RGB images
levels:
  1: {noise_std: [2.0, 4.0], blur_sigma: [0.3, 0.5]}
  2: {noise_std: [4.0, 8.0], blur_sigma: [0.5, 0.8]}
  3: {noise_std: [8.0, 12.0], blur_sigma: [0.8, 1.2]}
