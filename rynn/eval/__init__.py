"""Evaluation in the simulated suite (the rynn-eval CLI).

policies: the policy contract, built-ins and the checkpoint-loader registry; episode: one seeded, timed rollout;
harness: many rollouts over spawned workers; metrics: Wilson intervals and latency percentiles; report: JSON,
Markdown and the success chart; video: mp4 writing; evaluate: a whole run from an EvalConfig.
"""
