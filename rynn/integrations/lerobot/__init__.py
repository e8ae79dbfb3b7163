"""rynn and LeRobot, both directions. No module is imported here, so `import rynn.integrations.lerobot` stays cheap.

policy_loader: a checkpoint loader (one of `rynn.eval.policies.BUILTIN_LOADERS`: rynn-eval imports it when
`--policy` names a folder) for LeRobot `pretrained_model` folders and lerobot-train
output folders. See recipes/act-spatial.yaml for training ACT on a rynn dataset and evaluating it.

The LeRobot plugin (`--env.discover_packages_path=rynn.integrations.lerobot` imports every module below):
env (the `rynn` env type: the suite in lerobot-eval), configuration_rynn / modeling_rynn / processor_rynn (the `rynn`
policy type, a rynn checkpoint, and `rynn_expert`, the scripted expert) and export (`export_for_lerobot`, the files
`lerobot-eval --policy.path` needs beside a rynn checkpoint).
"""
