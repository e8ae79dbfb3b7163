"""LeRobot policies in rynn-eval.

policy_loader: a checkpoint loader (one of `rynn.eval.policies.BUILTIN_LOADERS`: rynn-eval imports it when
`--policy` names a folder) for LeRobot `pretrained_model` folders and lerobot-train
output folders. See recipes/act-spatial.yaml for training ACT on a rynn dataset and evaluating it.
"""
