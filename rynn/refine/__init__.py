"""GeoRefiner (seed 000): a plug-in refiner of any policy's nominal action chunk with gated, bounded residuals
computed from two-view geometry, language and the chunk's dynamics.

Modules: `config` (RefinerConfig), `adapter` (converters, calibrations, view adapter), `encoder` (text, geometry,
region Q-Former, action encoder), `model` (Refiner, Eqs. 2-4, heads, save/load), `losses`, `errors` (structured
action errors), `noisy_expert` (the `noisy-expert` base), `data` (sim episodes with depth/segmentation; stage 2's
nominal chunks from synthetic errors and, with `data.base_policy`, from a base policy), `base_chunks` (that base's
predictions on the recorded states, cached), `train` (the three stages), `policy` (RefinedPolicy and the rynn-eval
factory). Nothing is imported here, so that `import rynn.refine.errors` stays free of torch.
"""
